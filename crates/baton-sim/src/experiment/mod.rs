//! The paper's large experiment (Section VI-B, Fig. 6): every size × trial is planned with and
//! without transfers on the same scenario, and each result is re-checked by the independent
//! checker.
//!
//! - [`Fig6`] says what to run: the sizes, the reading of the window
//!   ([`WindowReading`]), and which arms ([`Mode`]): always **online** (the simulator executes
//!   the run, requests arriving at their release; its history is checked with
//!   `check_history`), and with [`Fig6::offline`] also **offline** (every request known at 0,
//!   planned by one auction, `auction::solve`; the plan is checked with `check`) and, with
//!   [`Fig6::improve`], **offline improved** (the plan without transfers improved by ruin and
//!   recreate, [`baton::improve`]: the strong baseline). [`Fig6::runs`] lists the runs ([`RunSpec`]);
//!   [`run_one`] performs one and [`run_all`] all of them on a rayon pool of its own, reporting
//!   each finished run to a callback (the CLI's progress bar).
//! - Every arm of a trial gets the seed [`trial_seed`]`(base, items, trial)`, so they plan the
//!   same requests and comparisons are paired: a ratio is taken per trial, then averaged.
//! - [`csv`] writes one row per run; [`summarize`] folds the runs into one [`SizeSummary`] per
//!   size; [`table`] and [`offline_table`] print those as Markdown.
//!
//! [`scale`] is issue 21's experiment: per-request latency against the fleet size.
//!
//! Nothing here draws: [`crate::plot`] does.
//!
//! ```
//! use baton_sim::experiment::{run_all, summarize, table, Fig6};
//!
//! let exp = Fig6 { sizes: vec![6], trials: 2, robots: 4, ..Fig6::paper() };
//! let (runs, _wall_seconds) = run_all(&exp, 1, &|_| {}).unwrap();
//! assert_eq!(runs.len(), 4);
//! assert!(runs.iter().all(|r| r.valid && !r.timed_out));
//! println!("{}", table(&summarize(&runs)));
//! ```

mod csv;
mod offline;
pub mod scale;
mod stats;
mod summary;
mod table;

pub use csv::{csv, csv_row, CSV_HEADER};
pub use stats::{latency_text, mean, percentile, std_dev, Estimate, Latency};
pub use summary::{summarize, ArmSummary, OfflineSummary, SizeSummary};
pub(crate) use table::failed_runs_line;
pub use table::{offline_table, table};

use crate::generate::{lower_bound, paper_grid, GridSpec, WindowReading};
use crate::sim::{simulate, SimConfig};
use baton::check::check_history;
use baton::improve::Budget;
use baton::model::Scenario;
use rayon::prelude::*;
use std::time::Instant;

/// What to run: the paper's defaults from [`Fig6::paper`].
#[derive(Clone, Debug)]
pub struct Fig6 {
    /// Numbers of items, one experiment size each.
    pub sizes: Vec<usize>,
    /// Trials per size.
    pub trials: usize,
    /// Robots in every scenario.
    pub robots: usize,
    /// Base seed; each trial's seed is derived from it with [`trial_seed`].
    pub base_seed: u64,
    /// What the ten-minute window bounds.
    pub reading: WindowReading,
    /// Simulator settings (the planner's auction switches are set per arm; the offline arms
    /// plan with the same auction switches).
    pub sim: SimConfig,
    /// Also plan every trial offline, with and without transfers ([`Mode::Offline`]).
    pub offline: bool,
    /// Also improve each offline plan without transfers within this budget
    /// ([`Mode::Improved`]; only with `offline`): the strong baseline. The plan with transfers
    /// is not improved: ruin and recreate with hand-overs costs over a second an iteration at
    /// 240 items (docs/experiment.md), a hundred times more than without.
    pub improve: Option<Budget>,
    /// Runs one after another, each planner's transfer bids on all of [`run_all`]'s threads:
    /// the latency of a planner that has the machine to itself. `false` (the default): one run
    /// per thread, for the shortest wall time. Results are the same either way (the auction's
    /// outcome does not depend on threads); only the latency figures differ.
    pub sequential: bool,
}

impl Fig6 {
    /// The paper's experiment: 20, 40, …, 240 items, 50 trials, 80 robots, online only.
    pub fn paper() -> Self {
        Fig6 {
            sizes: (1..=12).map(|k| 20 * k).collect(),
            trials: 50,
            robots: 80,
            base_seed: 1,
            reading: WindowReading::PickupAndDelivery,
            sim: SimConfig::default(),
            offline: false,
            improve: None,
            sequential: false,
        }
    }

    /// The modes this experiment runs, in order.
    pub fn modes(&self) -> Vec<Mode> {
        let mut modes = vec![Mode::Online];
        if self.offline {
            modes.push(Mode::Offline);
            if self.improve.is_some() {
                modes.push(Mode::Improved);
            }
        }
        modes
    }

    /// Every run, sizes in the order given, then trials, then modes ([`Fig6::modes`]), with
    /// transfers before without (the improved mode without transfers only).
    pub fn runs(&self) -> Vec<RunSpec> {
        let modes = self.modes();
        let mut v = Vec::with_capacity(self.sizes.len() * self.trials * 2 * modes.len());
        for &items in &self.sizes {
            for trial in 0..self.trials {
                let seed = trial_seed(self.base_seed, items, trial);
                for &mode in &modes {
                    // Only the baseline is improved (see `Fig6::improve`).
                    let arms: &[bool] = if mode == Mode::Improved {
                        &[false]
                    } else {
                        &[true, false]
                    };
                    for &transfers in arms {
                        v.push(RunSpec {
                            items,
                            trial,
                            seed,
                            transfers,
                            mode,
                            reading: self.reading,
                        });
                    }
                }
            }
        }
        v
    }

    /// The scenario of a run: the paper's grid with this experiment's robots, under the run's
    /// reading.
    pub fn scenario(&self, spec: &RunSpec) -> Scenario {
        let grid = GridSpec {
            reading: spec.reading,
            ..GridSpec::paper(spec.items, self.robots)
        };
        paper_grid(&grid, spec.seed)
    }
}

/// The seed of one trial: a mix (splitmix64) of the base seed, the size and the trial, so that
/// nearby inputs give unrelated scenarios and changing one size leaves the others alone.
pub fn trial_seed(base: u64, items: usize, trial: usize) -> u64 {
    let mut z = base
        .wrapping_add((items as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
        .wrapping_add((trial as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// How a run is planned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Mode {
    /// Executed by the simulator, each request reaching the planner at its release.
    Online,
    /// Every request known at time 0, planned by one auction (`baton solve`).
    Offline,
    /// The offline auction's plan improved by ruin and recreate within [`Fig6::improve`]
    /// (without transfers in [`Fig6::runs`]).
    Improved,
}

impl Mode {
    /// The name in `results.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Online => "online",
            Mode::Offline => "offline",
            Mode::Improved => "offline-improved",
        }
    }
}

/// One run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunSpec {
    /// Items in the scenario.
    pub items: usize,
    /// Trial number within the size, from 0.
    pub trial: usize,
    /// Seed of the scenario (and of the simulator's draws and the improver); the same for
    /// every arm of a trial.
    pub seed: u64,
    /// Transfers allowed (insertions only when false).
    pub transfers: bool,
    /// Online, offline or offline improved.
    pub mode: Mode,
    /// What the window bounds.
    pub reading: WindowReading,
}

/// What one run measured. Cost and its parts are the checker's, recomputed from the executed
/// history (online) or the plan (offline).
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// The run.
    pub spec: RunSpec,
    /// Total cost.
    pub cost: f64,
    /// Blocks driven.
    pub distance: f64,
    /// Minutes late, summed over items.
    pub lateness: f64,
    /// Items delivered late.
    pub late_items: usize,
    /// Hand-overs made.
    pub transfers_made: usize,
    /// Items delivered.
    pub delivered: usize,
    /// [`lower_bound`] of the scenario.
    pub lower_bound: f64,
    /// Wall-clock seconds of planning: the requests' answers summed (online), or the whole
    /// offline auction, improvement included.
    pub planning_seconds: f64,
    /// Wall-clock microseconds per request, in request order (online only; kept for pooled
    /// percentiles, not written to the CSV).
    pub latencies_us: Vec<f64>,
    /// Ruin-and-recreate iterations the improver ran (offline improved only).
    pub improve_iterations: u64,
    /// The checker found no violation.
    pub valid: bool,
    /// Violations the checker found.
    pub violations: usize,
    /// The simulator stopped at its time limit with work left (online only).
    pub timed_out: bool,
}

impl RunResult {
    /// Mean latency per request, µs (0 without requests).
    pub fn latency_mean_us(&self) -> f64 {
        mean(&self.latencies_us)
    }
    /// 99th percentile of latency per request, µs.
    pub fn latency_p99_us(&self) -> f64 {
        percentile(&self.latencies_us, 0.99)
    }
    /// Slowest request, µs.
    pub fn latency_max_us(&self) -> f64 {
        self.latencies_us.iter().copied().fold(0.0, f64::max)
    }
}

/// Performs one run of `exp` on its scenario ([`Fig6::scenario`]) and checks it. An improved
/// run plans the offline auction first ([`run_all`] shares that auction with the offline run).
pub fn run_one(spec: RunSpec, exp: &Fig6) -> RunResult {
    let sc = exp.scenario(&spec);
    match spec.mode {
        Mode::Online => run_online(spec, &sc, &exp.sim),
        Mode::Offline => offline::run(spec, &sc, &exp.sim, None).remove(0),
        Mode::Improved => {
            let budget = exp.improve.unwrap_or(Budget::Iterations(0));
            let auction = RunSpec {
                mode: Mode::Offline,
                ..spec
            };
            let mut both = offline::run(auction, &sc, &exp.sim, Some(budget));
            both.pop().expect("the improved run")
        }
    }
}

/// Simulates one online run on `sc` and checks its history.
fn run_online(spec: RunSpec, sc: &Scenario, sim: &SimConfig) -> RunResult {
    let out = simulate(sc, &sim.for_run(spec.seed, spec.transfers));
    let report = check_history(sc, &out.history);
    // The checker's totals, never the simulator's own: they are the ones that were verified.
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
        planning_seconds: out.latencies.iter().sum(),
        latencies_us: out.latencies.iter().map(|s| s * 1e6).collect(),
        improve_iterations: 0,
        valid: report.is_valid(),
        violations: report.violations.len(),
        timed_out: out.timed_out,
    }
}

/// The thread pool could not be started.
#[derive(Debug, thiserror::Error)]
#[error("cannot start {threads} worker threads: {source}")]
pub struct PoolError {
    /// Threads asked for.
    pub threads: usize,
    /// Why not.
    #[source]
    pub source: rayon::ThreadPoolBuildError,
}

impl PoolError {
    /// A pool of `threads` worker threads (0: one per core).
    pub fn pool(threads: usize) -> Result<rayon::ThreadPool, PoolError> {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|source| PoolError { threads, source })
    }
}

/// Runs every run of `exp` on `threads` threads (0: one per core), calling `done` as each one
/// finishes (from the worker threads, in any order). An offline run without transfers and its
/// improved run are one job (the improver starts from that auction's plan). Results come back in [`Fig6::runs`]
/// order, wall-clock seconds of the whole batch beside them.
pub fn run_all(
    exp: &Fig6,
    threads: usize,
    done: &(dyn Fn(&RunResult) + Sync),
) -> Result<(Vec<RunResult>, f64), PoolError> {
    let pool = PoolError::pool(threads)?;
    let mut jobs: Vec<RunSpec> = exp
        .runs()
        .into_iter()
        .filter(|s| s.mode != Mode::Improved)
        .collect();
    // Largest first, offline (the longer jobs) before online, so no big job is left alone at
    // the end while the other threads idle.
    jobs.sort_by_key(|s| (std::cmp::Reverse(s.items), s.mode == Mode::Online));
    let started = Instant::now();
    // With several runs at once, every thread of the pool is busy with a run of its own: a
    // planner splitting its bids over the pool only pays for the split, and a thread waiting
    // for a share another thread took may start a whole run of its own meanwhile. Each planner
    // then computes its bids on its own thread.
    let mut sim = exp.sim.clone();
    if !exp.sequential && pool.current_num_threads() > 1 {
        sim.planner.auction.parallel = false;
    }
    let one = |spec: &RunSpec| -> Vec<RunResult> {
        let sc = exp.scenario(spec);
        let rs = match spec.mode {
            Mode::Online => vec![run_online(*spec, &sc, &sim)],
            _ => offline::run(*spec, &sc, &sim, exp.improve.filter(|_| !spec.transfers)),
        };
        rs.iter().for_each(done);
        rs
    };
    let mut results: Vec<RunResult> = pool.install(|| {
        if exp.sequential {
            jobs.iter().flat_map(one).collect()
        } else {
            jobs.par_iter().flat_map(one).collect()
        }
    });
    let wall = started.elapsed().as_secs_f64();
    let size_rank = |items: usize| exp.sizes.iter().position(|&n| n == items);
    results.sort_by_key(|r| {
        let s = &r.spec;
        (size_rank(s.items), s.trial, s.mode, !s.transfers)
    });
    Ok((results, wall))
}

#[cfg(test)]
mod tests;
