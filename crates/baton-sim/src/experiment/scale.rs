//! The scale experiment (issue 21): per-request latency of the online planner against the
//! fleet size, 3 items per robot on the paper's grid, with and without transfers, on two maps:
//! at **constant density** (the grid's side grown with the square root of the fleet from 30 at
//! 80 robots, [`side_for`]: 80 → 30, 1000 → 106) and on the **fixed** 30×30 grid (denser as the
//! fleet grows).
//!
//! [`Scale`] says what to run; [`Scale::runs`] lists the runs ([`ScaleSpec`]), [`run_scale`]
//! performs them one after another (the latency is the planner's with the machine to itself)
//! and re-checks every executed history with the independent checker; [`scale_csv`] writes one
//! row per run and [`scale_table`] one Markdown row per map and fleet size, the latencies
//! pooled over the seeds ([`summarize_scale`]).
//!
//! ```
//! use baton_sim::experiment::scale::{run_scale, scale_table, summarize_scale, Scale};
//!
//! let exp = Scale { fleets: vec![4, 8], ..Scale::default() };
//! let runs = run_scale(&exp, &|_| {}).unwrap();
//! assert_eq!(runs.len(), 2 * 2 * 2); // fleets × maps × with/without transfers
//! assert!(runs.iter().all(|r| r.valid && !r.timed_out));
//! println!("{}", scale_table(&summarize_scale(&runs)));
//! ```

use super::stats::{latency_text, mean, percentile};
use crate::generate::{paper_grid, GridSpec};
use crate::sim::{simulate, SimConfig};
use baton::check::check_history;
use baton::format::bounds::too_long_to_simulate;
use baton::units::Time;
use std::time::Instant;

/// The paper's grid side, at the paper's fleet.
const PAPER_SIDE: f64 = 30.0;
/// The paper's fleet.
const PAPER_FLEET: f64 = 80.0;
/// Smallest side the generator is given (robots' start and end are 5 blocks apart).
const MIN_SIDE: u32 = 5;

/// Which map a run is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ScaleMap {
    /// The side grown with the square root of the fleet ([`side_for`]).
    Density,
    /// The paper's 30×30 grid whatever the fleet.
    Fixed,
}

impl ScaleMap {
    /// The name in the CSV and the table.
    pub fn name(self) -> &'static str {
        match self {
            ScaleMap::Density => "constant-density",
            ScaleMap::Fixed => "fixed-30",
        }
    }

    /// The grid side for a fleet of `robots`.
    pub fn side(self, robots: usize) -> u32 {
        match self {
            ScaleMap::Density => side_for(robots),
            ScaleMap::Fixed => PAPER_SIDE as u32,
        }
    }
}

/// The side that keeps the paper's density (80 robots on 30×30) for `robots` robots:
/// `round(30·√(robots/80))`, at least 5.
pub fn side_for(robots: usize) -> u32 {
    let side = (PAPER_SIDE * (robots as f64 / PAPER_FLEET).sqrt()).round();
    (side as u32).max(MIN_SIDE)
}

/// What to run.
#[derive(Clone, Debug)]
pub struct Scale {
    /// Fleet sizes.
    pub fleets: Vec<usize>,
    /// Items (requests) per robot.
    pub items_per_robot: usize,
    /// The maps, each run at every fleet size.
    pub maps: Vec<ScaleMap>,
    /// Scenario seeds; every map, size and arm runs on each (seed 1 is
    /// `baton generate grid --seed 1`).
    pub seeds: Vec<u64>,
    /// Simulator settings (the transfer switches are set per arm).
    pub sim: SimConfig,
}

impl Default for Scale {
    /// Issue 21's experiment: 80, 160, 320, 640 and 1000 robots, 3 items each, both maps, seed
    /// 1, robots reporting every 2 time units (at 1000 robots a report every unit would exceed
    /// the simulator's report bound).
    fn default() -> Self {
        Scale {
            fleets: vec![80, 160, 320, 640, 1000],
            items_per_robot: 3,
            maps: vec![ScaleMap::Density, ScaleMap::Fixed],
            seeds: vec![1],
            sim: SimConfig {
                report_interval: Time(2.0),
                ..SimConfig::default()
            },
        }
    }
}

/// One run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScaleSpec {
    /// The map.
    pub map: ScaleMap,
    /// Robots.
    pub robots: usize,
    /// Items.
    pub items: usize,
    /// Grid side.
    pub side: u32,
    /// Scenario seed.
    pub seed: u64,
    /// Transfers (and joint bids) on.
    pub transfers: bool,
}

impl Scale {
    /// Every run: maps in order, then fleet sizes, then seeds, with transfers before without.
    pub fn runs(&self) -> Vec<ScaleSpec> {
        let mut v = Vec::new();
        for &map in &self.maps {
            for &robots in &self.fleets {
                for &seed in &self.seeds {
                    for transfers in [true, false] {
                        v.push(ScaleSpec {
                            map,
                            robots,
                            items: robots * self.items_per_robot,
                            side: map.side(robots),
                            seed,
                            transfers,
                        });
                    }
                }
            }
        }
        v
    }
}

/// What one run measured; cost and hand-overs are the checker's.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaleResult {
    /// The run.
    pub spec: ScaleSpec,
    /// Wall-clock microseconds per request, in request order.
    pub latencies_us: Vec<f64>,
    /// Total cost of the executed history.
    pub cost: f64,
    /// Hand-overs made.
    pub transfers_made: usize,
    /// Items delivered.
    pub delivered: usize,
    /// The checker found no violation.
    pub valid: bool,
    /// The simulator stopped at its time limit with work left.
    pub timed_out: bool,
    /// Wall-clock seconds of the whole simulation.
    pub wall_seconds: f64,
}

/// A run the simulator refuses: the robots would report more often than it may simulate.
#[derive(Debug, thiserror::Error)]
#[error("{robots} robots × {items} items on {side}×{side}: {why}")]
pub struct TooLong {
    /// Robots.
    pub robots: usize,
    /// Items.
    pub items: usize,
    /// Grid side.
    pub side: u32,
    /// The simulator's reason.
    pub why: String,
}

/// Performs every run of `exp` in order, calling `done` after each; checks each history.
pub fn run_scale(exp: &Scale, done: &dyn Fn(&ScaleResult)) -> Result<Vec<ScaleResult>, TooLong> {
    let mut out = Vec::new();
    for spec in exp.runs() {
        let grid = GridSpec {
            size: spec.side,
            ..GridSpec::paper(spec.items, spec.robots)
        };
        let sc = paper_grid(&grid, spec.seed);
        if let Some(why) = too_long_to_simulate(&sc, exp.sim.report_interval.0) {
            let (robots, items, side) = (spec.robots, spec.items, spec.side);
            return Err(TooLong {
                robots,
                items,
                side,
                why,
            });
        }
        let cfg = exp.sim.for_run(spec.seed, spec.transfers);
        let started = Instant::now();
        let sim = simulate(&sc, &cfg);
        let wall_seconds = started.elapsed().as_secs_f64();
        let report = check_history(&sc, &sim.history);
        let r = ScaleResult {
            spec,
            latencies_us: sim.latencies.iter().map(|s| s * 1e6).collect(),
            cost: report.summary.cost,
            transfers_made: report.summary.transfers,
            delivered: report.summary.delivered,
            valid: report.is_valid(),
            timed_out: sim.timed_out,
            wall_seconds,
        };
        done(&r);
        out.push(r);
    }
    Ok(out)
}

/// Columns of [`scale_csv`].
pub const SCALE_CSV_HEADER: &str = "map,robots,items,side,seed,transfers,requests,\
latency_mean_us,latency_p50_us,latency_p99_us,latency_max_us,cost,transfers_made,delivered,\
valid,timed_out,wall_seconds";

/// One row per run, under [`SCALE_CSV_HEADER`].
pub fn scale_csv(runs: &[ScaleResult]) -> String {
    let mut s = format!("{SCALE_CSV_HEADER}\n");
    for r in runs {
        let l = &r.latencies_us;
        let max = l.iter().copied().fold(0.0, f64::max);
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.spec.map.name(),
            r.spec.robots,
            r.spec.items,
            r.spec.side,
            r.spec.seed,
            if r.spec.transfers { "on" } else { "off" },
            l.len(),
            mean(l),
            percentile(l, 0.5),
            percentile(l, 0.99),
            max,
            r.cost,
            r.transfers_made,
            r.delivered,
            r.valid,
            r.timed_out,
            r.wall_seconds,
        ));
    }
    s
}

/// One arm's latency at one map and size, pooled over the seeds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArmLatency {
    /// Mean, µs.
    pub mean_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
    /// Slowest request, µs.
    pub max_us: f64,
}

impl ArmLatency {
    fn of(runs: &[&ScaleResult]) -> Option<Self> {
        let all: Vec<f64> = runs
            .iter()
            .flat_map(|r| r.latencies_us.iter().copied())
            .collect();
        (!runs.is_empty()).then(|| ArmLatency {
            mean_us: mean(&all),
            p99_us: percentile(&all, 0.99),
            max_us: all.iter().copied().fold(0.0, f64::max),
        })
    }
}

/// One map and fleet size: both arms' latencies, and whether every run was valid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScalePoint {
    /// The map.
    pub map: ScaleMap,
    /// Robots.
    pub robots: usize,
    /// Items.
    pub items: usize,
    /// Grid side.
    pub side: u32,
    /// With transfers (`None` when that arm did not run).
    pub with: Option<ArmLatency>,
    /// Without transfers.
    pub without: Option<ArmLatency>,
    /// Every history checker-valid and no run timed out.
    pub valid: bool,
}

/// One [`ScalePoint`] per map and fleet size, in run order.
pub fn summarize_scale(runs: &[ScaleResult]) -> Vec<ScalePoint> {
    let mut keys: Vec<(ScaleMap, usize)> = Vec::new();
    for r in runs {
        if !keys.contains(&(r.spec.map, r.spec.robots)) {
            keys.push((r.spec.map, r.spec.robots));
        }
    }
    keys.into_iter()
        .map(|(map, robots)| {
            let of = |t: bool| -> Vec<&ScaleResult> {
                runs.iter()
                    .filter(|r| (r.spec.map, r.spec.robots, r.spec.transfers) == (map, robots, t))
                    .collect()
            };
            let (with, without) = (of(true), of(false));
            let first = with.first().or(without.first()).map(|r| r.spec);
            ScalePoint {
                map,
                robots,
                items: first.map_or(0, |s| s.items),
                side: first.map_or(0, |s| s.side),
                with: ArmLatency::of(&with),
                without: ArmLatency::of(&without),
                valid: with.iter().chain(&without).all(|r| r.valid && !r.timed_out),
            }
        })
        .collect()
}

/// The Markdown table: one row per map and fleet size, mean / p99 per request of each arm.
pub fn scale_table(points: &[ScalePoint]) -> String {
    let mut s = String::from(
        "| map | robots × items | grid | with transfers (mean / p99) | without (mean / p99) | \
         histories |\n| --- | --- | --- | --- | --- | --- |\n",
    );
    let arm = |a: Option<ArmLatency>| {
        a.map_or("—".to_string(), |a| {
            format!("{} / {}", latency_text(a.mean_us), latency_text(a.p99_us))
        })
    };
    for p in points {
        s.push_str(&format!(
            "| {} | {} × {} | {}×{} | {} | {} | {} |\n",
            p.map.name(),
            p.robots,
            p.items,
            p.side,
            p.side,
            arm(p.with),
            arm(p.without),
            if p.valid { "valid" } else { "INVALID" },
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_side_keeps_the_papers_density() {
        assert_eq!(side_for(80), 30);
        assert_eq!(side_for(320), 60);
        assert_eq!(side_for(1000), 106);
        assert_eq!(side_for(1), MIN_SIDE);
        assert_eq!(ScaleMap::Fixed.side(1000), 30);
    }

    #[test]
    fn runs_list_every_map_size_seed_and_arm() {
        let exp = Scale {
            fleets: vec![4, 8],
            seeds: vec![1, 2],
            ..Scale::default()
        };
        let runs = exp.runs();
        assert_eq!(runs.len(), 2 * 2 * 2 * 2);
        assert_eq!(runs[0].items, 12);
        assert!(runs[0].transfers && !runs[1].transfers);
        assert_eq!(runs.last().map(|r| r.map), Some(ScaleMap::Fixed));
    }
}
