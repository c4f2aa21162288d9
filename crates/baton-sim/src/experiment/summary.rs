//! Folding runs into one [`SizeSummary`] per size: every arm's estimates and the paired ratios
//! between arms (taken per trial on the same scenario, then averaged).

use super::stats::{mean, percentile, Estimate, Latency};
use super::{Mode, RunResult};

/// One size of the experiment. The online arms' fields come first (they are the paper's
/// Fig. 6); [`SizeSummary::offline`] holds the offline arms when they ran.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeSummary {
    /// Items.
    pub items: usize,
    /// Cost with transfers, online.
    pub cost_with: Estimate,
    /// Cost without transfers, online.
    pub cost_without: Estimate,
    /// Paired ratio cost with / cost without, per trial, online.
    pub ratio: Estimate,
    /// Hand-overs per run, online with transfers.
    pub transfers: Estimate,
    /// The lower bound (the same scenarios for every arm).
    pub lower_bound: Estimate,
    /// Cost with transfers / lower bound, per trial, online.
    pub bound_with: Estimate,
    /// Cost without transfers / lower bound, per trial, online.
    pub bound_without: Estimate,
    /// Latency with transfers.
    pub latency_with: Latency,
    /// Latency without transfers.
    pub latency_without: Latency,
    /// The offline arms, when the experiment ran them.
    pub offline: Option<OfflineSummary>,
    /// Runs (of any arm) the checker rejected.
    pub invalid: usize,
    /// Runs that hit the simulator's time limit.
    pub timed_out: usize,
}

/// One arm at one size.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArmSummary {
    /// Cost.
    pub cost: Estimate,
    /// Cost / lower bound, per trial.
    pub bound: Estimate,
    /// Hand-overs per run.
    pub transfers: Estimate,
    /// Planning seconds per run (the whole offline auction, improvement included).
    pub seconds: Estimate,
    /// Improver iterations per run.
    pub iterations: Estimate,
}

/// The offline arms at one size, and the paired ratios that tell a weak baseline from
/// transfers. `None` where the improved arm did not run.
#[derive(Clone, Debug, PartialEq)]
pub struct OfflineSummary {
    /// Offline auction with transfers.
    pub with: ArmSummary,
    /// Offline auction without transfers.
    pub without: ArmSummary,
    /// Improved, without transfers: the strong baseline.
    pub improved_without: Option<ArmSummary>,
    /// Offline with / offline without: transfers against the auction's own baseline.
    pub with_vs_without: Estimate,
    /// Offline without / online without: how the offline auction's baseline compares with the
    /// online one's.
    pub without_vs_online: Estimate,
    /// Offline with (auction only) / improved without: transfers against the strong baseline.
    pub with_vs_improved_without: Option<Estimate>,
    /// Online with / improved without: the paper's planner against the strong baseline.
    pub online_with_vs_improved_without: Option<Estimate>,
}

/// One summary per size, in order of first appearance. A trial counts toward a paired ratio
/// only when both its arms are present.
pub fn summarize(results: &[RunResult]) -> Vec<SizeSummary> {
    let mut sizes: Vec<usize> = Vec::new();
    for r in results {
        if !sizes.contains(&r.spec.items) {
            sizes.push(r.spec.items);
        }
    }
    sizes
        .into_iter()
        .map(|items| {
            let at: Vec<&RunResult> = results.iter().filter(|r| r.spec.items == items).collect();
            summarize_size(items, &at)
        })
        .collect()
}

/// An arm: the mode and whether transfers were allowed.
type Arm = (Mode, bool);

fn arm<'a>(at: &[&'a RunResult], (mode, transfers): Arm) -> Vec<&'a RunResult> {
    at.iter()
        .copied()
        .filter(|r| r.spec.mode == mode && r.spec.transfers == transfers)
        .collect()
}

fn values(rs: &[&RunResult], f: impl Fn(&RunResult) -> f64) -> Vec<f64> {
    rs.iter().map(|r| f(r)).collect()
}

fn per_bound(rs: &[&RunResult]) -> Estimate {
    let v: Vec<f64> = rs
        .iter()
        .filter(|r| r.lower_bound > 0.0)
        .map(|r| r.cost / r.lower_bound)
        .collect();
    Estimate::of(&v)
}

/// Cost of arm `a` / cost of arm `b`, per trial where both ran.
fn paired(at: &[&RunResult], a: Arm, b: Arm) -> Estimate {
    let bs = arm(at, b);
    let ratios: Vec<f64> = arm(at, a)
        .iter()
        .filter_map(|x| {
            let y = bs.iter().find(|y| y.spec.trial == x.spec.trial)?;
            (y.cost > 0.0).then(|| x.cost / y.cost)
        })
        .collect();
    Estimate::of(&ratios)
}

fn latency(rs: &[&RunResult]) -> Latency {
    let pooled: Vec<f64> = rs
        .iter()
        .flat_map(|r| r.latencies_us.iter().copied())
        .collect();
    Latency {
        mean_us: mean(&pooled),
        p99_us: percentile(&pooled, 0.99),
    }
}

fn arm_summary(rs: &[&RunResult]) -> ArmSummary {
    ArmSummary {
        cost: Estimate::of(&values(rs, |r| r.cost)),
        bound: per_bound(rs),
        transfers: Estimate::of(&values(rs, |r| r.transfers_made as f64)),
        seconds: Estimate::of(&values(rs, |r| r.planning_seconds)),
        iterations: Estimate::of(&values(rs, |r| r.improve_iterations as f64)),
    }
}

const ONLINE_WITH: Arm = (Mode::Online, true);
const ONLINE_WITHOUT: Arm = (Mode::Online, false);
const OFFLINE_WITH: Arm = (Mode::Offline, true);
const OFFLINE_WITHOUT: Arm = (Mode::Offline, false);
const IMPROVED_WITHOUT: Arm = (Mode::Improved, false);

fn summarize_size(items: usize, at: &[&RunResult]) -> SizeSummary {
    let (with, without) = (arm(at, ONLINE_WITH), arm(at, ONLINE_WITHOUT));
    let mut trials: Vec<&RunResult> = Vec::new();
    for r in at {
        if !trials.iter().any(|t| t.spec.trial == r.spec.trial) {
            trials.push(r);
        }
    }
    SizeSummary {
        items,
        cost_with: Estimate::of(&values(&with, |r| r.cost)),
        cost_without: Estimate::of(&values(&without, |r| r.cost)),
        ratio: paired(at, ONLINE_WITH, ONLINE_WITHOUT),
        transfers: Estimate::of(&values(&with, |r| r.transfers_made as f64)),
        lower_bound: Estimate::of(&values(&trials, |r| r.lower_bound)),
        bound_with: per_bound(&with),
        bound_without: per_bound(&without),
        latency_with: latency(&with),
        latency_without: latency(&without),
        offline: offline_summary(at),
        invalid: at.iter().filter(|r| !r.valid).count(),
        timed_out: at.iter().filter(|r| r.timed_out).count(),
    }
}

fn offline_summary(at: &[&RunResult]) -> Option<OfflineSummary> {
    let (with, without) = (arm(at, OFFLINE_WITH), arm(at, OFFLINE_WITHOUT));
    if with.is_empty() && without.is_empty() {
        return None;
    }
    let improved = arm(at, IMPROVED_WITHOUT);
    let when = |e: Estimate| (!improved.is_empty()).then_some(e);
    Some(OfflineSummary {
        with: arm_summary(&with),
        without: arm_summary(&without),
        improved_without: (!improved.is_empty()).then(|| arm_summary(&improved)),
        with_vs_without: paired(at, OFFLINE_WITH, OFFLINE_WITHOUT),
        without_vs_online: paired(at, OFFLINE_WITHOUT, ONLINE_WITHOUT),
        with_vs_improved_without: when(paired(at, OFFLINE_WITH, IMPROVED_WITHOUT)),
        online_with_vs_improved_without: when(paired(at, ONLINE_WITH, IMPROVED_WITHOUT)),
    })
}
