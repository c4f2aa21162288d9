//! Figures of the building study (`baton experiment building`): `building-delivered`
//! (delivered %, with and without transfers, per cell) and `building-cost` (the paired cost
//! ratio with / without per cell), bars with the 95% interval of the mean as whiskers. Cells are labelled
//! `site mix W` (W: H hard, S soft windows).

use super::{font_ready, png_figure, svg_figure, PlotError, FAMILY, WITH, WITHOUT};
use crate::building_study::CellSummary;
use crate::building_study::Mix;
use crate::experiment::Estimate;
use baton::model::WindowKind;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// These figures are wider than Fig. 6's: one pair of bars per cell.
const SIZE: (u32, u32) = (1200, 600);

/// The figures, by file stem.
const FIGURES: [&str; 2] = ["building-delivered", "building-cost"];

type Chart<DB> = fn(&DrawingArea<DB, Shift>, &[CellSummary]) -> Result<(), String>;

/// One series of bars: a legend entry and a value per cell.
struct Arm {
    label: &'static str,
    color: RGBColor,
    bars: Vec<Estimate>,
}

fn chart<DB: DrawingBackend>(name: &str) -> Chart<DB> {
    if name == "building-cost" {
        |root, s| {
            let arm = Arm {
                label: "cost with / without transfers, paired (1: no change)",
                color: WITH,
                bars: s.iter().map(|c| c.cost_ratio).collect(),
            };
            let caption = "Cost with transfers / cost without, per trial";
            bar_chart(root, s, caption, "cost ratio", &[arm])
        }
    } else {
        |root, s| {
            let arms = [
                Arm {
                    label: "with transfers",
                    color: WITH,
                    bars: s.iter().map(|c| c.with.delivered_pct).collect(),
                },
                Arm {
                    label: "without transfers",
                    color: WITHOUT,
                    bars: s.iter().map(|c| c.without.delivered_pct).collect(),
                },
            ];
            bar_chart(root, s, "Items delivered", "delivered %", &arms)
        }
    }
}

/// Writes the SVG figures into `dir`; returns their paths.
pub fn draw_building_svgs(s: &[CellSummary], dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    if s.is_empty() {
        return Err(PlotError::Empty);
    }
    let _ = font_ready();
    let mut written = Vec::new();
    for name in FIGURES {
        let path = dir.join(format!("{name}.svg"));
        svg_figure(&path, SIZE, |root| chart(name)(root, s))?;
        written.push(path);
    }
    Ok(written)
}

/// Writes the PNG figures into `dir` (needs a font, see [`super::FONT_PATHS`]).
pub fn draw_building_pngs(s: &[CellSummary], dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    if s.is_empty() {
        return Err(PlotError::Empty);
    }
    font_ready()?;
    let mut written = Vec::new();
    for name in FIGURES {
        let path = dir.join(format!("{name}.png"));
        png_figure(&path, SIZE, |root| chart(name)(root, s))?;
        written.push(path);
    }
    Ok(written)
}

/// A cell's label under its bars.
fn label(c: &CellSummary) -> String {
    let w = match c.cell.windows {
        WindowKind::Hard => "H",
        WindowKind::Soft => "S",
    };
    let mix = match c.cell.mix {
        Mix::Quarter => "1/4",
        m => m.name(),
    };
    format!("{} {mix} {w}", c.cell.site.name())
}

/// Bars of each arm side by side per cell, whiskers ± the 95% half-width, a hand-drawn legend.
fn bar_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &[CellSummary],
    caption: &str,
    y_desc: &str,
    arms: &[Arm],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let top = arms
        .iter()
        .flat_map(|a| &a.bars)
        .map(|x| x.mean + x.ci95)
        .fold(0.0, f64::max);
    let top = if top > 0.0 { top * 1.15 } else { 1.0 };
    let decimals = if top < 10.0 { 1 } else { 0 };
    let n = s.len();
    let labels: Vec<String> = s.iter().map(label).collect();
    let trials = s.first().map_or(0, |c| c.with.cost.n);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("{caption} ({trials} trials per cell)"),
            (FAMILY, 22),
        )
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(72)
        .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..top)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n.max(1))
        .x_label_formatter(&|x| {
            let i = x.round();
            let at = i as usize;
            if (x - i).abs() < 1e-6 && i >= 0.0 && at < labels.len() {
                labels[at].clone()
            } else {
                String::new()
            }
        })
        .y_desc(y_desc)
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 16))
        .y_label_formatter(&|y| format!("{y:.decimals$}"))
        .light_line_style(RGBColor(246, 246, 246))
        .draw()
        .map_err(e)?;
    let width = 0.8 / arms.len().max(1) as f64;
    for (k, arm) in arms.iter().enumerate() {
        let dx = -0.4 + width * (k as f64 + 0.5);
        let half = width * 0.45;
        chart
            .draw_series(arm.bars.iter().enumerate().map(|(i, b)| {
                let x = i as f64 + dx;
                Rectangle::new(
                    [(x - half, 0.0), (x + half, b.mean)],
                    arm.color.mix(0.8).filled(),
                )
            }))
            .map_err(e)?;
        chart
            .draw_series(arm.bars.iter().enumerate().map(|(i, b)| {
                let x = i as f64 + dx;
                let (lo, hi) = ((b.mean - b.ci95).max(0.0), b.mean + b.ci95);
                PathElement::new(vec![(x, lo), (x, hi)], BLACK.stroke_width(1))
            }))
            .map_err(e)?;
    }
    legend(&mut chart, top, arms)
}

/// The arms' colours, top left inside the plot.
fn legend<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    top: f64,
    arms: &[Arm],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    for (k, arm) in arms.iter().enumerate() {
        let (text, color) = (arm.label, arm.color);
        let y = top * (0.97 - 0.05 * k as f64);
        let x = -0.4;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x, y - top * 0.015), (x + 0.25, y + top * 0.015)],
                color.filled(),
            )))
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(Text::new(
                text.to_string(),
                (x + 0.35, y + top * 0.015),
                (FAMILY, 14),
            )))
            .map_err(e)?;
    }
    Ok(())
}
