//! The summary recomputed from the actions alone, and its comparison with the file's.

use super::resolve::{Loc, Run};
use super::transfers::Matching;
use super::{close, tol, Ctx, Rule};
use crate::format::plan::{ActionKindWire, Summary};
use crate::model::WindowKind;

/// Recomputes the summary. Unknown robots and repeated plans are left out; legs to unknown nodes
/// count zero (they are reported as location violations).
pub(super) fn recompute(ctx: &Ctx<'_>, runs: &[Run<'_>], matching: &Matching) -> Summary {
    let sc = ctx.sc;
    let p = &sc.params;
    let mut s = Summary::default();
    for run in runs {
        s.distance += run
            .acts
            .windows(2)
            .filter_map(|w| Loc::leg(ctx, run.robot, w[0].loc, w[1].loc))
            .map(|d| d.0)
            .sum::<f64>();
        let mut used = false;
        for a in &run.acts {
            used |= a.moves_item();
            if a.kind != ActionKindWire::Deliver {
                continue;
            }
            s.delivered += 1;
            let (Some(m), true) = (a.item, a.timed) else {
                continue;
            };
            // Plans: only soft windows are priced (a late hard deliver is a window violation).
            // Histories: real delays make hard deliveries late too, and that lateness counts.
            if sc.window_kind(m) == WindowKind::Soft || ctx.history() {
                let latest = sc.items[m].latest.0;
                let late = (a.time - latest).max(0.0);
                s.lateness += late;
                if late > tol(a.time, latest) {
                    s.late_items += 1;
                }
            }
        }
        s.robots_used += usize::from(used);
    }
    s.transfers = matching.pairs();
    s.rejected = ctx.plan.rejected.len();
    s.cost = p.distance_cost * s.distance
        + p.k_late * s.lateness
        + p.transfer_cost * s.transfers as f64
        + p.robot_fixed_cost * s.robots_used as f64;
    s
}

/// Reports every field where the file's summary differs from the recomputed one.
pub(super) fn compare(ctx: &mut Ctx<'_>, got: &Summary) {
    let file = &ctx.plan.summary;
    let floats = [
        ("cost", file.cost, got.cost),
        ("distance", file.distance, got.distance),
        ("lateness", file.lateness, got.lateness),
    ];
    let counts = [
        ("late_items", file.late_items, got.late_items),
        ("transfers", file.transfers, got.transfers),
        ("delivered", file.delivered, got.delivered),
        ("rejected", file.rejected, got.rejected),
        ("robots_used", file.robots_used, got.robots_used),
    ];
    let mut diffs: Vec<String> = floats
        .into_iter()
        .filter(|&(_, f, g)| !close(f, g))
        .map(|(name, f, g)| format!("summary.{name} is {f} in the file but {g} recomputed"))
        .collect();
    diffs.extend(
        counts
            .into_iter()
            .filter(|&(_, f, g)| f != g)
            .map(|(name, f, g)| format!("summary.{name} is {f} in the file but {g} recomputed")),
    );
    for d in diffs {
        ctx.push(Rule::Cost, None, None, None, d);
    }
}
