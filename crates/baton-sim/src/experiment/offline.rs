//! The offline arms: every request known at time 0, planned by one auction
//! (`baton::auction::solve`, the batch of `baton solve`) and, with a budget, improved by ruin
//! and recreate (`baton::improve`). Nothing is executed: the plan is what the robots would
//! drive without faults, and the independent checker (`check`, the plan rules) validates it
//! and recomputes its cost.
//!
//! The items' windows are the online runs' own, so the arms differ only in what the planner
//! knows and when: the offline auction still cannot retrieve an item before its `earliest`.

use super::{Mode, RunResult, RunSpec};
use crate::bound::lower_bound;
use crate::sim::SimConfig;
use baton::auction::{solve, AuctionOptions};
use baton::check::check;
use baton::format::plan_file;
use baton::improve::{improve, Budget, ImproveOptions};
use baton::model::Scenario;
use baton::schedule::Schedule;
use std::time::Instant;

/// Plans `sc` offline for `spec` (its `transfers`; `mode` [`Mode::Offline`]): the auction's
/// result, then, with a budget, the improved plan's (`mode` [`Mode::Improved`], its planning
/// time counting the auction's too). The improver is seeded with the trial's seed and allowed
/// hand-overs exactly when the auction was.
pub(super) fn run(
    spec: RunSpec,
    sc: &Scenario,
    sim: &SimConfig,
    budget: Option<Budget>,
) -> Vec<RunResult> {
    let opts = AuctionOptions {
        transfers: spec.transfers,
        joint: spec.transfers,
        ..sim.planner.auction
    };
    let started = Instant::now();
    let (mut sched, _) = solve(sc, opts);
    let auction_seconds = started.elapsed().as_secs_f64();
    let spec = RunSpec {
        mode: Mode::Offline,
        ..spec
    };
    let mut out = vec![checked(spec, sc, &sched, auction_seconds, 0)];
    if let Some(budget) = budget {
        let io = ImproveOptions {
            transfers: spec.transfers,
            seed: spec.seed,
        };
        let stats = improve(sc, &mut sched, budget, io);
        let seconds = started.elapsed().as_secs_f64();
        let spec = RunSpec {
            mode: Mode::Improved,
            ..spec
        };
        out.push(checked(spec, sc, &sched, seconds, stats.iterations));
    }
    out
}

/// The run's result from the checker's verdict on the plan of `sched`.
fn checked(
    spec: RunSpec,
    sc: &Scenario,
    sched: &Schedule,
    seconds: f64,
    iterations: u64,
) -> RunResult {
    let report = check(sc, &plan_file(sc, sched));
    let s = &report.summary;
    RunResult {
        spec,
        cost: s.cost,
        distance: s.distance,
        lateness: s.lateness,
        late_items: s.late_items,
        transfers_made: s.transfers,
        delivered: s.delivered,
        lower_bound: lower_bound(sc),
        planning_seconds: seconds,
        latencies_us: Vec::new(),
        improve_iterations: iterations,
        valid: report.is_valid(),
        violations: report.violations.len(),
        timed_out: false,
    }
}
