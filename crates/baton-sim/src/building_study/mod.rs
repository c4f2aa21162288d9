//! The building study (issue 22, item 5): where transfers pay. Paired online runs with and
//! without transfers on the generated office tower ([`crate::building`]) and on an imported
//! Open-RMF office graph ([`office`]), across fleet mixes ([`Mix`]: how many robots may go
//! everywhere, the others bound to one zone) and both window kinds, every executed history
//! re-checked by the independent checker (`baton::check::check_history`).
//!
//! - [`Study`] says what to run; [`Study::cells`] lists the cells ([`Cell`]: site × mix ×
//!   windows) and [`Study::runs`] every run ([`RunSpec`]). Both arms of a trial plan the same
//!   scenario (seed [`crate::experiment::trial_seed`]), so differences are paired.
//! - [`run_one`] simulates one run ([`crate::sim::simulate`], requests arriving at their
//!   release) and [`run_all`] all of them on a rayon pool of its own.
//! - [`summarize`] folds runs into one [`CellSummary`] per cell (95% intervals over trials,
//!   paired differences with − without); [`table`] prints them, [`csv`] writes one row per run.
//!
//! ```
//! use baton_sim::building_study::{run_all, summarize, table, Study};
//!
//! let study = Study { trials: 1, floors: 2, robots: 4, items: 6, ..Study::new() };
//! let (runs, _) = run_all(&study, 1, &|_| {}).unwrap();
//! assert!(runs.iter().all(|r| r.valid));
//! println!("{}", table(&summarize(&runs)));
//! ```

mod csv;
pub mod office;
mod summary;
mod table;

pub use csv::{csv, read_csv, CSV_HEADER};
pub use summary::{summarize, CellSummary};
pub use table::{table, TABLE_COLUMNS};

use crate::building::{office_tower, TowerSpec};
use crate::experiment::{trial_seed, PoolError};
use crate::sim::{simulate, SimConfig};
use baton::check::check_history;
use baton::model::{Scenario, WindowKind};
use rayon::prelude::*;
use std::time::Instant;

/// Where a cell runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Site {
    /// The generated office tower: free robots ride lifts, bound ones keep to their floor.
    Tower,
    /// The imported Open-RMF office graph: free robots drive everywhere, bound ones keep to
    /// one wing ([`office`]).
    Office,
}

impl Site {
    /// The name in tables and the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Site::Tower => "tower",
            Site::Office => "office",
        }
    }
}

/// How many robots of the fleet are free (ride lifts, or drive the whole office); the others
/// are bound to one zone (a floor, a wing).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Mix {
    /// Every robot is free: zones play no part.
    All,
    /// One robot in four (at least one).
    Quarter,
    /// Exactly one.
    One,
    /// None: every robot is bound to its zone.
    Zero,
}

impl Mix {
    /// Every mix, most free first.
    pub const ALL: [Mix; 4] = [Mix::All, Mix::Quarter, Mix::One, Mix::Zero];

    /// How many of `robots` are free.
    pub fn free(self, robots: usize) -> usize {
        match self {
            Mix::All => robots,
            Mix::Quarter => (robots / 4).max(1).min(robots),
            Mix::One => robots.min(1),
            Mix::Zero => 0,
        }
    }

    /// The name in tables and the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Mix::All => "all",
            Mix::Quarter => "quarter",
            Mix::One => "one",
            Mix::Zero => "none",
        }
    }
}

/// The name of a window kind in tables and the CSV.
pub fn windows_name(w: WindowKind) -> &'static str {
    match w {
        WindowKind::Hard => "hard",
        WindowKind::Soft => "soft",
    }
}

/// One cell of the study: a site, a fleet mix and a window kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cell {
    /// Where.
    pub site: Site,
    /// Which robots are free.
    pub mix: Mix,
    /// Hard or soft windows for every item.
    pub windows: WindowKind,
}

/// What to run; [`Study::new`] has the defaults.
#[derive(Clone, Debug)]
pub struct Study {
    /// Trials per cell.
    pub trials: usize,
    /// Base seed.
    pub base_seed: u64,
    /// Tower floors.
    pub floors: usize,
    /// Tower robots.
    pub robots: usize,
    /// Items per scenario (both sites).
    pub items: usize,
    /// Tower mixes.
    pub mixes: Vec<Mix>,
    /// Window kinds.
    pub windows: Vec<WindowKind>,
    /// The office: its imported map (a scenario with robots, no items) and how many robots to
    /// put on it; `None` runs the tower only.
    pub office: Option<(Scenario, usize)>,
    /// Office mixes (with 4 robots, one in four is one).
    pub office_mixes: Vec<Mix>,
    /// Simulator settings (the auction's transfer switches are set per arm).
    pub sim: SimConfig,
}

impl Study {
    /// 4 floors, 12 robots, 60 items, 20 trials, every mix, both window kinds, no office.
    pub fn new() -> Self {
        Study {
            trials: 20,
            base_seed: 1,
            floors: 4,
            robots: 12,
            items: 60,
            mixes: Mix::ALL.to_vec(),
            windows: vec![WindowKind::Hard, WindowKind::Soft],
            office: None,
            office_mixes: vec![Mix::All, Mix::One, Mix::Zero],
            sim: SimConfig::default(),
        }
    }

    /// Every cell: the tower's, then the office's; mixes, then windows, in the order given.
    pub fn cells(&self) -> Vec<Cell> {
        let mut v = Vec::new();
        let mut site = |site: Site, mixes: &[Mix]| {
            for &mix in mixes {
                for &windows in &self.windows {
                    v.push(Cell { site, mix, windows });
                }
            }
        };
        site(Site::Tower, &self.mixes);
        if self.office.is_some() {
            site(Site::Office, &self.office_mixes);
        }
        v
    }

    /// Every run: cells, trials, then with transfers before without.
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut v = Vec::new();
        for (c, cell) in self.cells().into_iter().enumerate() {
            for trial in 0..self.trials {
                // The same scenario for every mix and window kind of a site and trial: the
                // cells differ only in the fleet and the windows.
                let seed = trial_seed(self.base_seed, cell.site as usize, trial);
                for transfers in [true, false] {
                    v.push(RunSpec {
                        cell,
                        cell_index: c,
                        trial,
                        seed,
                        transfers,
                    });
                }
            }
        }
        v
    }

    /// The scenario of a run (the same for both arms of a trial).
    pub fn scenario(&self, spec: &RunSpec) -> Scenario {
        let c = spec.cell;
        match (c.site, &self.office) {
            (Site::Office, Some((base, robots))) => {
                let spec_o = office::OfficeSpec {
                    robots: *robots,
                    free: c.mix.free(*robots),
                    items: self.items,
                    windows: c.windows,
                };
                office::office(base, &spec_o, spec.seed)
            }
            _ => {
                let mut t = TowerSpec::new(self.floors, self.robots, self.items);
                t.lift_robots = c.mix.free(self.robots);
                t.windows = c.windows;
                office_tower(&t, spec.seed).scenario
            }
        }
    }
}

impl Default for Study {
    fn default() -> Self {
        Study::new()
    }
}

/// One run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunSpec {
    /// Its cell.
    pub cell: Cell,
    /// The cell's position in [`Study::cells`].
    pub cell_index: usize,
    /// Trial within the cell, from 0.
    pub trial: usize,
    /// Scenario seed.
    pub seed: u64,
    /// Transfers allowed.
    pub transfers: bool,
}

/// What one run measured; cost and its parts are the checker's, from the executed history.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// The run.
    pub spec: RunSpec,
    /// Items in the scenario.
    pub items: usize,
    /// Items no single robot can carry from pickup to dropoff inside its zone: no plan without
    /// transfers can deliver them.
    pub need_handover: usize,
    /// Of those, items no chain of robots can carry either: nobody can deliver them.
    pub unbridgeable: usize,
    /// Items delivered.
    pub delivered: usize,
    /// Total cost.
    pub cost: f64,
    /// Distance driven (m).
    pub distance: f64,
    /// Seconds late, summed over deliveries.
    pub lateness: f64,
    /// Hand-overs made.
    pub transfers_made: usize,
    /// Wall-clock milliseconds per request, mean over the run's requests.
    pub latency_ms: f64,
    /// Slowest request (ms).
    pub latency_max_ms: f64,
    /// The checker found no violation.
    pub valid: bool,
    /// Violations the checker found.
    pub violations: usize,
    /// The first few of them, in words (for the list of failed runs).
    pub first_violations: Vec<String>,
    /// The simulator stopped at its time limit with work left.
    pub timed_out: bool,
}

impl RunResult {
    /// Delivered items in percent of all items.
    pub fn delivered_pct(&self) -> f64 {
        if self.items == 0 {
            100.0
        } else {
            100.0 * self.delivered as f64 / self.items as f64
        }
    }
}

/// Items of `sc` no single robot can carry alone, and of those the ones no chain can.
pub fn handover_needs(sc: &Scenario) -> (usize, usize) {
    let groups = baton::model::zone_groups(sc);
    let mut need = 0;
    let mut never = 0;
    for it in &sc.items {
        let alone = (0..sc.robots.len()).any(|r| {
            let m = sc.robot_map(r);
            sc.robots[r].capacity >= it.size
                && m.dist(sc.robots[r].start, it.pickup).is_finite()
                && m.dist(it.pickup, it.dropoff).is_finite()
        });
        if !alone {
            need += 1;
            if !baton::model::can_bridge(sc, &groups, it.pickup, it.dropoff) {
                never += 1;
            }
        }
    }
    (need, never)
}

/// Simulates one run of `study` and checks its history.
pub fn run_one(spec: RunSpec, study: &Study) -> RunResult {
    let sc = study.scenario(&spec);
    run_on(spec, &sc, &study.sim)
}

fn run_on(spec: RunSpec, sc: &Scenario, sim: &SimConfig) -> RunResult {
    let out = simulate(sc, &sim.for_run(spec.seed, spec.transfers));
    let report = check_history(sc, &out.history);
    let s = &report.summary;
    let (need_handover, unbridgeable) = handover_needs(sc);
    let n = out.latencies.len().max(1) as f64;
    RunResult {
        spec,
        items: sc.items.len(),
        need_handover,
        unbridgeable,
        delivered: s.delivered,
        cost: s.cost,
        distance: s.distance,
        lateness: s.lateness,
        transfers_made: s.transfers,
        latency_ms: out.latencies.iter().sum::<f64>() * 1e3 / n,
        latency_max_ms: out.latencies.iter().copied().fold(0.0, f64::max) * 1e3,
        valid: report.is_valid(),
        violations: report.violations.len(),
        first_violations: report
            .violations
            .iter()
            .take(3)
            .map(|v| v.to_string())
            .collect(),
        timed_out: out.timed_out,
    }
}

/// Runs every run of `study` on `threads` threads (0: one per core), calling `done` as each
/// finishes; results in [`Study::runs`] order, with the batch's wall-clock seconds.
pub fn run_all(
    study: &Study,
    threads: usize,
    done: &(dyn Fn(&RunResult) + Sync),
) -> Result<(Vec<RunResult>, f64), PoolError> {
    let pool = PoolError::pool(threads)?;
    let mut jobs = study.runs();
    // Runs with transfers and few free robots are the long ones: start them first.
    jobs.sort_by_key(|s| (!s.transfers, std::cmp::Reverse(s.cell.mix)));
    let mut sim = study.sim.clone();
    if pool.current_num_threads() > 1 {
        // One run per thread: a planner splitting its bids over a busy pool only pays for it.
        sim.planner.auction.parallel = false;
    }
    let started = Instant::now();
    let mut results: Vec<RunResult> = pool.install(|| {
        jobs.par_iter()
            .map(|spec| {
                let r = run_on(*spec, &study.scenario(spec), &sim);
                done(&r);
                r
            })
            .collect()
    });
    let wall = started.elapsed().as_secs_f64();
    results.sort_by_key(|r| (r.spec.cell_index, r.spec.trial, !r.spec.transfers));
    Ok((results, wall))
}

#[cfg(test)]
mod tests;
