//! Robot timelines as SVG, in the spirit of the paper's Figs. 4 and 5: one lane per robot, time
//! to the right; each action a box as long as it lasts (retrieve, deliver, transfer send and
//! receive), a line joining the two robots of a hand-over, a cross where a robot died, and dashed
//! lines where the planner re-planned. Written by hand as SVG text: a few rectangles, lines and
//! labels need no plotting library, and the file is the same byte for byte on every machine.

use baton::format::plan::{ActionKindWire as K, PlanFile};
use std::fmt::Write;

/// One panel: a plan or an executed history, and the times the planner re-planned.
pub struct Panel<'a> {
    /// Title above the lanes.
    pub title: String,
    /// The plan or history.
    pub plan: &'a PlanFile,
    /// Re-planning moments: time and a short label.
    pub marks: Vec<(f64, String)>,
}

const W: f64 = 1000.0;
const LEFT: f64 = 110.0;
const RIGHT: f64 = 30.0;
const LANE: f64 = 46.0;
const HEAD: f64 = 54.0;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The short label of an item: what follows its last `-` (`item-3` → `3`).
fn short(id: &str) -> &str {
    id.rsplit('-')
        .next()
        .filter(|s| !s.is_empty())
        .unwrap_or(id)
}

fn color(k: K) -> &'static str {
    match k {
        K::Retrieve => "#2e7d32",
        K::Deliver => "#1565c0",
        K::TransferSend | K::TransferReceive => "#ef6c00",
        K::Return => "#6a1b9a",
        _ => "#9e9e9e",
    }
}

fn last_time(p: &PlanFile) -> f64 {
    p.robots
        .iter()
        .flat_map(|r| {
            r.actions
                .iter()
                .map(|a| a.time + a.duration)
                .chain(r.died_at)
        })
        .filter(|t| t.is_finite())
        .fold(0.0, f64::max)
}

/// The SVG document of the panels, stacked, on one shared time axis.
pub fn svg(title: &str, panels: &[Panel<'_>]) -> String {
    let tmax = panels
        .iter()
        .map(|p| last_time(p.plan).max(p.marks.iter().map(|m| m.0).fold(0.0, f64::max)))
        .fold(60.0, f64::max);
    let tmax = (tmax / 60.0).ceil() * 60.0;
    let x = |t: f64| LEFT + (W - LEFT - RIGHT) * t / tmax;
    let heights: Vec<f64> = panels
        .iter()
        .map(|p| HEAD + LANE * p.plan.robots.len() as f64 + 34.0)
        .collect();
    let legend_h = 40.0;
    let total_h = 36.0 + heights.iter().sum::<f64>() + legend_h;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{total_h}" viewBox="0 0 {W} {total_h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" font-size="16" font-weight="bold">{}</text>"#,
        LEFT,
        esc(title)
    );
    let mut top = 36.0;
    for (p, h) in panels.iter().zip(&heights) {
        panel(&mut s, p, top, tmax, &x);
        top += h;
    }
    legend(&mut s, top + 10.0);
    s.push_str("</svg>\n");
    s
}

fn panel(s: &mut String, p: &Panel<'_>, top: f64, tmax: f64, x: &dyn Fn(f64) -> f64) {
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" font-size="14">{}</text>"#,
        LEFT,
        top + 16.0,
        esc(&p.title)
    );
    let lane_y = |i: usize| top + HEAD + LANE * i as f64 + LANE / 2.0;
    let n = p.plan.robots.len();
    let bottom = top + HEAD + LANE * n as f64;
    // Time axis: a tick a minute.
    let mut t = 0.0;
    while t <= tmax + 1e-9 {
        let _ = writeln!(
            s,
            r##"<line x1="{0:.1}" y1="{1:.1}" x2="{0:.1}" y2="{2:.1}" stroke="#eeeeee"/><text x="{0:.1}" y="{3:.1}" text-anchor="middle" fill="#555">{4}</text>"##,
            x(t),
            top + HEAD - 6.0,
            bottom,
            bottom + 14.0,
            if t == 0.0 {
                "0".to_string()
            } else {
                format!("{} min", t / 60.0)
            }
        );
        t += 60.0;
    }
    // Labels of marks alternate between two rows so that close marks stay readable.
    for (k, (m, label)) in p.marks.iter().enumerate() {
        let row = if k % 2 == 0 { 0.0 } else { 11.0 };
        let _ = writeln!(
            s,
            r##"<line x1="{0:.1}" y1="{1:.1}" x2="{0:.1}" y2="{2:.1}" stroke="#757575" stroke-dasharray="4 3"/><text x="{3:.1}" y="{4:.1}" fill="#555" font-size="10">{5}</text>"##,
            x(*m),
            top + HEAD - 14.0 - row,
            bottom,
            x(*m) + 2.0,
            top + HEAD - 16.0 - row,
            esc(label)
        );
    }
    let index = |id: &str| p.plan.robots.iter().position(|r| r.id == id);
    for (i, r) in p.plan.robots.iter().enumerate() {
        let y = lane_y(i);
        let first = r.actions.first().map_or(0.0, |a| a.time);
        let last = r
            .died_at
            .or_else(|| r.actions.last().map(|a| a.time + a.duration))
            .unwrap_or(first);
        let _ = writeln!(
            s,
            r##"<text x="{:.1}" y="{:.1}" text-anchor="end" dominant-baseline="middle">{}</text><line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#bdbdbd" stroke-width="3"/>"##,
            LEFT - 10.0,
            y,
            esc(&r.id),
            x(first),
            x(last)
        );
        for a in &r.actions {
            if !matches!(
                a.kind,
                K::Retrieve | K::Deliver | K::TransferSend | K::TransferReceive | K::Return
            ) || a.carried
            {
                continue;
            }
            let (x0, x1) = (x(a.time), x(a.time + a.duration).max(x(a.time) + 3.0));
            let _ = writeln!(
                s,
                r#"<rect x="{x0:.1}" y="{:.1}" width="{:.1}" height="14" fill="{}" rx="2"/>"#,
                y - 7.0,
                x1 - x0,
                color(a.kind)
            );
            let label = a.item.as_deref().map(short).unwrap_or("");
            // A hand-over with a robot drawn above is labelled below its box, clear of the arrow.
            let partner_above = matches!(a.kind, K::TransferSend | K::TransferReceive)
                && a.partner.as_deref().and_then(index).is_some_and(|j| j < i);
            let ly = if partner_above { y + 19.0 } else { y - 10.0 };
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{ly:.1}" text-anchor="middle" font-size="11">{}</text>"#,
                (x0 + x1) / 2.0,
                esc(label)
            );
            if a.kind == K::TransferSend {
                if let Some(j) = a.partner.as_deref().and_then(index) {
                    let _ = writeln!(
                        s,
                        r#"<line x1="{0:.1}" y1="{1:.1}" x2="{0:.1}" y2="{2:.1}" stroke="{3}" stroke-width="2" marker-end="url(#arrow)"/>"#,
                        (x0 + x1) / 2.0,
                        y + if j > i { 7.0 } else { -7.0 },
                        lane_y(j) + if j > i { -8.0 } else { 8.0 },
                        color(a.kind)
                    );
                }
            }
        }
        if let Some(d) = r.died_at {
            let (cx, c) = (x(d), 7.0);
            let _ = writeln!(
                s,
                r##"<path d="M{:.1} {:.1} L{:.1} {:.1} M{:.1} {:.1} L{:.1} {:.1}" stroke="#c62828" stroke-width="3"/><text x="{:.1}" y="{:.1}" fill="#c62828" font-size="11">died</text>"##,
                cx - c,
                y - c,
                cx + c,
                y + c,
                cx - c,
                y + c,
                cx + c,
                y - c,
                cx + 10.0,
                y + 4.0
            );
        }
    }
}

fn legend(s: &mut String, y: f64) {
    s.push_str(r##"<defs><marker id="arrow" viewBox="0 0 10 10" refX="8" refY="5" markerWidth="6" markerHeight="6" orient="auto-start-reverse"><path d="M0 0 L10 5 L0 10 z" fill="#ef6c00"/></marker></defs>"##);
    s.push('\n');
    let items = [
        (K::Retrieve, "retrieve"),
        (K::Deliver, "deliver"),
        (K::TransferSend, "transfer (arrow: sender to receiver)"),
    ];
    let mut xx = LEFT;
    for (k, name) in items {
        let _ = writeln!(
            s,
            r#"<rect x="{xx:.1}" y="{:.1}" width="18" height="12" fill="{}" rx="2"/><text x="{:.1}" y="{:.1}">{name}</text>"#,
            y,
            color(k),
            xx + 24.0,
            y + 10.0
        );
        xx += 40.0 + 7.0 * name.len() as f64;
    }
    let _ = writeln!(
        s,
        r##"<path d="M{0:.1} {1:.1} L{2:.1} {3:.1} M{0:.1} {3:.1} L{2:.1} {1:.1}" stroke="#c62828" stroke-width="3"/><text x="{4:.1}" y="{5:.1}">robot died</text>"##,
        xx,
        y,
        xx + 12.0,
        y + 12.0,
        xx + 18.0,
        y + 10.0
    );
    xx += 100.0;
    let _ = writeln!(
        s,
        r##"<line x1="{0:.1}" y1="{1:.1}" x2="{0:.1}" y2="{2:.1}" stroke="#757575" stroke-dasharray="4 3"/><text x="{3:.1}" y="{4:.1}">request or re-plan</text>"##,
        xx,
        y - 2.0,
        y + 14.0,
        xx + 6.0,
        y + 10.0
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use baton::format::plan::{ActionEntry, RobotPlan};

    fn act(
        kind: K,
        item: Option<&str>,
        partner: Option<&str>,
        time: f64,
        duration: f64,
    ) -> ActionEntry {
        ActionEntry {
            id: None,
            kind,
            item: item.map(String::from),
            partner: partner.map(String::from),
            location: Some("x".into()),
            time,
            duration,
            carried: false,
        }
    }

    #[test]
    fn every_action_transfer_and_death_is_drawn() {
        let plan = PlanFile {
            robots: vec![
                RobotPlan {
                    id: "r1".into(),
                    actions: vec![
                        act(K::Start, None, None, 0.0, 0.0),
                        act(K::Retrieve, Some("item-1"), None, 0.0, 20.0),
                        act(K::TransferSend, Some("item-1"), Some("r2"), 50.0, 25.0),
                        act(K::End, None, None, 75.0, 0.0),
                    ],
                    died_at: None,
                },
                RobotPlan {
                    id: "r2".into(),
                    actions: vec![
                        act(K::Start, None, None, 0.0, 0.0),
                        act(K::TransferReceive, Some("item-1"), Some("r1"), 50.0, 25.0),
                        act(K::Deliver, Some("item-1"), None, 120.0, 20.0),
                    ],
                    died_at: Some(150.0),
                },
            ],
            ..PlanFile::default()
        };
        let doc = svg(
            "t",
            &[Panel {
                title: "p".into(),
                plan: &plan,
                marks: vec![(10.0, "request 2".into())],
            }],
        );
        assert!(doc.starts_with("<svg") && doc.ends_with("</svg>\n"));
        // Four action boxes plus three legend swatches.
        assert_eq!(doc.matches("<rect x=").count(), 4 + 3);
        assert_eq!(doc.matches("marker-end=").count(), 1);
        assert!(doc.contains(">died</text>"));
        assert!(doc.contains(">request 2</text>"));
        // Three minutes of axis for a run that ends at 150 s.
        assert!(doc.contains(">3 min</text>") && !doc.contains(">4 min</text>"));
    }
}
