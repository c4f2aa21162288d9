//! The offline arms' figures: every arm's mean cost, and the paired ratios between arms.

use super::*;
use crate::experiment::{ArmSummary, Estimate, OfflineSummary};

fn curve(
    s: &[SizeSummary],
    label: &'static str,
    color: RGBColor,
    f: impl Fn(&SizeSummary, &OfflineSummary) -> Option<(f64, f64)>,
) -> Option<Curve> {
    let points: Vec<(f64, f64, f64)> = s
        .iter()
        .filter_map(|s| {
            let (mean, spread) = f(s, s.offline.as_ref()?)?;
            Some((s.items as f64, mean, spread))
        })
        .collect();
    (!points.is_empty()).then_some(Curve {
        label,
        color,
        points,
    })
}

/// Mean cost only: five bands on top of each other would hide the lines; the paired
/// ratios carry the spread.
fn mean(a: Option<&ArmSummary>) -> Option<(f64, f64)> {
    a.map(|a| (a.cost.mean, 0.0))
}

pub(super) fn cost_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &[SizeSummary],
) -> Result<(), String> {
    let curves: Vec<Curve> = [
        curve(s, "online without transfers", WITHOUT, |s, _| {
            Some((s.cost_without.mean, 0.0))
        }),
        curve(s, "offline with transfers", OFFLINE_WITH, |_, o| {
            mean(Some(&o.with))
        }),
        curve(s, "offline without transfers", OFFLINE_WITHOUT, |_, o| {
            mean(Some(&o.without))
        }),
        curve(s, "online with transfers", WITH, |s, _| {
            Some((s.cost_with.mean, 0.0))
        }),
        curve(s, "improved without transfers", IMPROVED_WITHOUT, |_, o| {
            mean(o.improved_without.as_ref())
        }),
    ]
    .into_iter()
    .flatten()
    .collect();
    let bound: Vec<(f64, f64)> = s
        .iter()
        .filter(|s| s.offline.is_some())
        .map(|s| (s.items as f64, s.lower_bound.mean))
        .collect();
    let extra = [("lower bound", BLACK, true)];
    let caption = "Mean cost, offline arms and the online baseline";
    band_chart(root, caption, "cost", &curves, Some(&bound), &extra)
}

fn ci(e: Option<Estimate>) -> Option<(f64, f64)> {
    e.map(|e| (e.mean, e.ci95))
}

pub(super) fn ratio_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &[SizeSummary],
) -> Result<(), String> {
    let curves: Vec<Curve> = [
        curve(s, "online: with / without", WITH, |s, _| ci(Some(s.ratio))),
        curve(s, "offline: with / without", OFFLINE_WITH, |_, o| {
            ci(Some(o.with_vs_without))
        }),
        curve(
            s,
            "offline with / improved without",
            IMPROVED_WITHOUT,
            |_, o| ci(o.with_vs_improved_without),
        ),
        curve(
            s,
            "online with / improved without",
            ONLINE_VS_IMPROVED,
            |_, o| ci(o.online_with_vs_improved_without),
        ),
        curve(
            s,
            "offline without / online without",
            OFFLINE_WITHOUT,
            |_, o| ci(Some(o.without_vs_online)),
        ),
    ]
    .into_iter()
    .flatten()
    .collect();
    let one: Vec<(f64, f64)> = curves
        .first()
        .map(|c| c.points.iter().map(|p| (p.0, 1.0)).collect())
        .unwrap_or_default();
    let caption = "Paired cost ratios per trial (±95% interval)";
    band_chart(
        root,
        caption,
        "cost ratio",
        &curves,
        Some(&one),
        &[("1", BLACK, true)],
    )
}
