//! Folding the study's runs into one [`CellSummary`] per cell: each arm's estimates over the
//! trials, and the paired differences with − without (taken per trial on the same scenario).

use super::{Cell, RunResult};
use crate::experiment::Estimate;

/// One arm (with or without transfers) of one cell, over its trials.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArmEstimates {
    /// Delivered items, % of all items.
    pub delivered_pct: Estimate,
    /// Cost (the checker's).
    pub cost: Estimate,
    /// Seconds late, summed over deliveries.
    pub lateness: Estimate,
    /// Hand-overs per run.
    pub transfers: Estimate,
    /// Mean planning latency per request (ms).
    pub latency_ms: Estimate,
}

/// One cell.
#[derive(Clone, Debug, PartialEq)]
pub struct CellSummary {
    /// The cell.
    pub cell: Cell,
    /// Items per scenario.
    pub items: Estimate,
    /// Items no single robot can carry alone, % of all items (the same for both arms).
    pub need_handover_pct: Estimate,
    /// Items nobody can carry, % of all items.
    pub unbridgeable_pct: Estimate,
    /// With transfers.
    pub with: ArmEstimates,
    /// Without transfers.
    pub without: ArmEstimates,
    /// Delivered % with − without, per trial.
    pub delivered_gain: Estimate,
    /// Cost with − without, per trial.
    pub cost_diff: Estimate,
    /// Cost with / without, per trial (trials where the cost without is positive).
    pub cost_ratio: Estimate,
    /// Lateness with − without, per trial.
    pub lateness_diff: Estimate,
    /// Runs the checker rejected.
    pub invalid: usize,
    /// Runs that hit the simulator's time limit.
    pub timed_out: usize,
}

fn arm(rs: &[&RunResult]) -> ArmEstimates {
    let of =
        |f: &dyn Fn(&RunResult) -> f64| Estimate::of(&rs.iter().map(|r| f(r)).collect::<Vec<_>>());
    ArmEstimates {
        delivered_pct: of(&|r| r.delivered_pct()),
        cost: of(&|r| r.cost),
        lateness: of(&|r| r.lateness),
        transfers: of(&|r| r.transfers_made as f64),
        latency_ms: of(&|r| r.latency_ms),
    }
}

/// Per trial where both arms ran, `f(with, without)`.
fn paired(
    with: &[&RunResult],
    without: &[&RunResult],
    f: impl Fn(&RunResult, &RunResult) -> Option<f64>,
) -> Estimate {
    let v: Vec<f64> = with
        .iter()
        .filter_map(|w| {
            let o = without.iter().find(|o| o.spec.trial == w.spec.trial)?;
            f(w, o)
        })
        .collect();
    Estimate::of(&v)
}

/// One summary per cell, in order of first appearance.
pub fn summarize(results: &[RunResult]) -> Vec<CellSummary> {
    let mut cells: Vec<(usize, Cell)> = Vec::new();
    for r in results {
        if !cells.iter().any(|c| c.0 == r.spec.cell_index) {
            cells.push((r.spec.cell_index, r.spec.cell));
        }
    }
    cells
        .into_iter()
        .map(|(index, cell)| {
            let at: Vec<&RunResult> = results
                .iter()
                .filter(|r| r.spec.cell_index == index)
                .collect();
            summarize_cell(cell, &at)
        })
        .collect()
}

fn summarize_cell(cell: Cell, at: &[&RunResult]) -> CellSummary {
    let with: Vec<&RunResult> = at.iter().copied().filter(|r| r.spec.transfers).collect();
    let without: Vec<&RunResult> = at.iter().copied().filter(|r| !r.spec.transfers).collect();
    let pct = |n: usize, r: &RunResult| 100.0 * n as f64 / r.items.max(1) as f64;
    let each = |f: &dyn Fn(&RunResult) -> f64| {
        Estimate::of(&without.iter().map(|r| f(r)).collect::<Vec<_>>())
    };
    CellSummary {
        cell,
        items: each(&|r| r.items as f64),
        need_handover_pct: each(&|r| pct(r.need_handover, r)),
        unbridgeable_pct: each(&|r| pct(r.unbridgeable, r)),
        with: arm(&with),
        without: arm(&without),
        delivered_gain: paired(&with, &without, |w, o| {
            Some(w.delivered_pct() - o.delivered_pct())
        }),
        cost_diff: paired(&with, &without, |w, o| Some(w.cost - o.cost)),
        cost_ratio: paired(&with, &without, |w, o| {
            (o.cost > 0.0).then(|| w.cost / o.cost)
        }),
        lateness_diff: paired(&with, &without, |w, o| Some(w.lateness - o.lateness)),
        invalid: at.iter().filter(|r| !r.valid).count(),
        timed_out: at.iter().filter(|r| r.timed_out).count(),
    }
}
