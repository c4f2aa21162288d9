//! The paper's large experiment (Section VI-B, Fig. 6), online: every size × trial is simulated
//! twice on the same scenario, with and without transfers, and each executed history is re-checked
//! by the independent checker.
//!
//! - [`Fig6`] says what to run; [`Fig6::runs`] lists the runs ([`RunSpec`]), and [`run_all`]
//!   executes them on a rayon pool of its own, reporting each finished run to a callback (the
//!   CLI's progress bar).
//! - Both arms of a pair get the seed [`trial_seed`]`(base, items, trial)`, so they plan the same
//!   requests and the comparison is paired: the ratio is taken per trial, then averaged.
//! - [`csv`] writes one row per run; [`summarize`] folds the runs into one [`SizeSummary`] per
//!   size (means, standard deviations and 95% confidence intervals); [`table`] prints those as
//!   Markdown.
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

use crate::generate::{lower_bound, paper_grid, GridSpec};
use crate::sim::{simulate, SimConfig};
use baton::check::check_history;
use rayon::prelude::*;
use std::fmt::Write;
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
    /// Simulator settings (the planner's auction switches are set per arm).
    pub sim: SimConfig,
    /// Runs one after another, each planner's transfer bids on all of [`run_all`]'s threads:
    /// the latency of a planner that has the machine to itself. `false` (the default): one run
    /// per thread, for the shortest wall time. Results are the same either way (the auction's
    /// outcome does not depend on threads); only the latency figures differ.
    pub sequential: bool,
}

impl Fig6 {
    /// The paper's experiment: 20, 40, …, 240 items, 50 trials, 80 robots.
    pub fn paper() -> Self {
        Fig6 {
            sizes: (1..=12).map(|k| 20 * k).collect(),
            trials: 50,
            robots: 80,
            base_seed: 1,
            sim: SimConfig::default(),
            sequential: false,
        }
    }

    /// Every run, sizes in the order given, then trials, then with transfers before without.
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut v = Vec::with_capacity(self.sizes.len() * self.trials * 2);
        for &items in &self.sizes {
            for trial in 0..self.trials {
                let seed = trial_seed(self.base_seed, items, trial);
                for transfers in [true, false] {
                    v.push(RunSpec {
                        items,
                        trial,
                        seed,
                        transfers,
                    });
                }
            }
        }
        v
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

/// One simulated run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunSpec {
    /// Items in the scenario.
    pub items: usize,
    /// Trial number within the size, from 0.
    pub trial: usize,
    /// Seed of the scenario (and of the simulator's draws); the same for both arms.
    pub seed: u64,
    /// Transfers allowed (insertions only when false).
    pub transfers: bool,
}

/// What one run measured. Cost and its parts are recomputed from the executed history.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// The run.
    pub spec: RunSpec,
    /// Total cost of the executed history.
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
    /// Wall-clock seconds the planner spent answering requests, summed.
    pub planning_seconds: f64,
    /// Wall-clock microseconds per request, in request order (kept for pooled percentiles;
    /// not written to the CSV).
    pub latencies_us: Vec<f64>,
    /// The checker found no violation in the history.
    pub valid: bool,
    /// Violations the checker found.
    pub violations: usize,
    /// The simulator stopped at its time limit with work left.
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

/// Simulates one run on `paper_grid(&GridSpec::paper(items, robots), seed)` and checks it.
pub fn run_one(spec: RunSpec, robots: usize, sim: &SimConfig) -> RunResult {
    let sc = paper_grid(&GridSpec::paper(spec.items, robots), spec.seed);
    let mut cfg = sim.clone();
    cfg.seed = spec.seed;
    cfg.planner.auction.transfers = spec.transfers;
    cfg.planner.auction.joint = spec.transfers;
    let out = simulate(&sc, &cfg);
    let report = check_history(&sc, &out.history);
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
        lower_bound: lower_bound(&sc),
        planning_seconds: out.latencies.iter().sum(),
        latencies_us: out.latencies.iter().map(|s| s * 1e6).collect(),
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

/// Runs every run of `exp` on `threads` threads (0: one per core), calling `done` as each one
/// finishes (from the worker threads, in any order). Results come back in [`Fig6::runs`] order,
/// wall-clock seconds of the whole batch beside them.
pub fn run_all(
    exp: &Fig6,
    threads: usize,
    done: &(dyn Fn(&RunResult) + Sync),
) -> Result<(Vec<RunResult>, f64), PoolError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|source| PoolError { threads, source })?;
    let mut specs = exp.runs();
    // Largest first, so no big run is left alone at the end while the other threads idle.
    specs.sort_by_key(|s| std::cmp::Reverse(s.items));
    let started = Instant::now();
    // With several runs at once, every thread of the pool is busy with a run of its own: a
    // planner splitting its bids over the pool only pays for the split, and a thread waiting
    // for a share another thread took may start a whole run of its own meanwhile. Each planner
    // then computes its bids on its own thread.
    let mut sim = exp.sim.clone();
    if !exp.sequential && pool.current_num_threads() > 1 {
        sim.planner.auction.parallel = false;
    }
    let one = |spec: &RunSpec| {
        let r = run_one(*spec, exp.robots, &sim);
        done(&r);
        r
    };
    let mut results: Vec<RunResult> = pool.install(|| {
        if exp.sequential {
            specs.iter().map(one).collect()
        } else {
            specs.par_iter().map(one).collect()
        }
    });
    let wall = started.elapsed().as_secs_f64();
    let size_rank = |items: usize| exp.sizes.iter().position(|&n| n == items);
    results.sort_by_key(|r| (size_rank(r.spec.items), r.spec.trial, !r.spec.transfers));
    Ok((results, wall))
}

/// Columns of [`csv`], in order.
pub const CSV_HEADER: &str = "items,trial,seed,transfers,cost,distance,lateness,late_items,\
transfers_made,delivered,lower_bound,planning_seconds_total,latency_mean_us,latency_p99_us,\
latency_max_us,valid,timed_out";

/// One CSV row (no newline); numbers in Rust's shortest round-trip form.
pub fn csv_row(r: &RunResult) -> String {
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        r.spec.items,
        r.spec.trial,
        r.spec.seed,
        if r.spec.transfers { "on" } else { "off" },
        r.cost,
        r.distance,
        r.lateness,
        r.late_items,
        r.transfers_made,
        r.delivered,
        r.lower_bound,
        r.planning_seconds,
        r.latency_mean_us(),
        r.latency_p99_us(),
        r.latency_max_us(),
        r.valid,
        r.timed_out,
    )
}

/// The whole CSV: header, then one row per run, each line ending in a newline.
pub fn csv(results: &[RunResult]) -> String {
    let mut out = String::with_capacity(64 * (results.len() + 1));
    out.push_str(CSV_HEADER);
    out.push('\n');
    for r in results {
        out.push_str(&csv_row(r));
        out.push('\n');
    }
    out
}

/// Arithmetic mean (0 for no values).
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        0.0
    } else {
        xs.iter().sum::<f64>() / xs.len() as f64
    }
}

/// Sample standard deviation (n − 1 in the denominator; 0 for fewer than two values).
pub fn std_dev(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return 0.0;
    }
    let m = mean(xs);
    let ss: f64 = xs.iter().map(|x| (x - m) * (x - m)).sum();
    (ss / (xs.len() - 1) as f64).sqrt()
}

/// The `p`-quantile (0 ≤ p ≤ 1) by nearest rank: the smallest value with at least a fraction `p`
/// of the values at or below it (0 for no values).
pub fn percentile(xs: &[f64], p: f64) -> f64 {
    if xs.is_empty() {
        return 0.0;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = (p.clamp(0.0, 1.0) * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

/// Mean, spread and a normal 95% confidence interval of a sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Estimate {
    /// Sample size.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
    /// Half-width of the 95% interval of the mean: 1.96 · std / √n.
    pub ci95: f64,
}

impl Estimate {
    /// The estimate of `xs`.
    pub fn of(xs: &[f64]) -> Self {
        let n = xs.len();
        let std = std_dev(xs);
        Estimate {
            n,
            mean: mean(xs),
            std,
            ci95: if n == 0 {
                0.0
            } else {
                1.96 * std / (n as f64).sqrt()
            },
        }
    }
}

/// Per-request latency of one arm at one size, pooled over its runs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Latency {
    /// Mean, µs.
    pub mean_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
}

/// One size of the experiment, both arms.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeSummary {
    /// Items.
    pub items: usize,
    /// Cost with transfers.
    pub cost_with: Estimate,
    /// Cost without transfers.
    pub cost_without: Estimate,
    /// Paired ratio cost with / cost without, per trial.
    pub ratio: Estimate,
    /// Hand-overs per run, with transfers.
    pub transfers: Estimate,
    /// The lower bound (the same scenarios for both arms).
    pub lower_bound: Estimate,
    /// Cost with transfers / lower bound, per trial.
    pub bound_with: Estimate,
    /// Cost without transfers / lower bound, per trial.
    pub bound_without: Estimate,
    /// Latency with transfers.
    pub latency_with: Latency,
    /// Latency without transfers.
    pub latency_without: Latency,
    /// Runs whose history the checker rejected.
    pub invalid: usize,
    /// Runs that hit the simulator's time limit.
    pub timed_out: usize,
}

/// One summary per size, in order of first appearance. A trial counts toward the paired ratio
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
        .map(|items| summarize_size(items, results))
        .collect()
}

fn summarize_size(items: usize, results: &[RunResult]) -> SizeSummary {
    let at: Vec<&RunResult> = results.iter().filter(|r| r.spec.items == items).collect();
    let arm = |on: bool| -> Vec<&RunResult> {
        at.iter()
            .copied()
            .filter(|r| r.spec.transfers == on)
            .collect()
    };
    let (with, without) = (arm(true), arm(false));
    let values = |rs: &[&RunResult], f: fn(&RunResult) -> f64| -> Vec<f64> {
        rs.iter().map(|r| f(r)).collect()
    };
    let per_bound = |rs: &[&RunResult]| -> Vec<f64> {
        rs.iter()
            .filter(|r| r.lower_bound > 0.0)
            .map(|r| r.cost / r.lower_bound)
            .collect()
    };
    let ratios: Vec<f64> = with
        .iter()
        .filter_map(|w| {
            let o = without.iter().find(|o| o.spec.trial == w.spec.trial)?;
            (o.cost > 0.0).then(|| w.cost / o.cost)
        })
        .collect();
    let latency = |rs: &[&RunResult]| {
        let pooled: Vec<f64> = rs
            .iter()
            .flat_map(|r| r.latencies_us.iter().copied())
            .collect();
        Latency {
            mean_us: mean(&pooled),
            p99_us: percentile(&pooled, 0.99),
        }
    };
    let mut trials: Vec<&RunResult> = Vec::new();
    for r in &at {
        if !trials.iter().any(|t| t.spec.trial == r.spec.trial) {
            trials.push(r);
        }
    }
    SizeSummary {
        items,
        cost_with: Estimate::of(&values(&with, |r| r.cost)),
        cost_without: Estimate::of(&values(&without, |r| r.cost)),
        ratio: Estimate::of(&ratios),
        transfers: Estimate::of(&values(&with, |r| r.transfers_made as f64)),
        lower_bound: Estimate::of(&values(&trials, |r| r.lower_bound)),
        bound_with: Estimate::of(&per_bound(&with)),
        bound_without: Estimate::of(&per_bound(&without)),
        latency_with: latency(&with),
        latency_without: latency(&without),
        invalid: at.iter().filter(|r| !r.valid).count(),
        timed_out: at.iter().filter(|r| r.timed_out).count(),
    }
}

/// A latency in the unit that reads best: µs below a millisecond, ms above.
pub fn latency_text(us: f64) -> String {
    if us < 1000.0 {
        format!("{us:.0} µs")
    } else {
        format!("{:.1} ms", us / 1000.0)
    }
}

/// The summaries as a Markdown table, one row per size, with a legend below.
pub fn table(summaries: &[SizeSummary]) -> String {
    let mut out = String::new();
    out.push_str(
        "| items | cost with transfers | cost without | with / without (paired) | transfers \
         | with / bound | without / bound | latency with (mean, p99) | latency without (mean, p99) \
         |\n",
    );
    out.push_str("|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for s in summaries {
        let _ = writeln!(
            out,
            "| {} | {:.1} ± {:.1} | {:.1} ± {:.1} | {:.3} ± {:.3} | {:.2} ± {:.2} | {:.3} ± {:.3} \
             | {:.3} ± {:.3} | {}, {} | {}, {} |",
            s.items,
            s.cost_with.mean,
            s.cost_with.std,
            s.cost_without.mean,
            s.cost_without.std,
            s.ratio.mean,
            s.ratio.ci95,
            s.transfers.mean,
            s.transfers.ci95,
            s.bound_with.mean,
            s.bound_with.ci95,
            s.bound_without.mean,
            s.bound_without.ci95,
            latency_text(s.latency_with.mean_us),
            latency_text(s.latency_with.p99_us),
            latency_text(s.latency_without.mean_us),
            latency_text(s.latency_without.p99_us),
        );
    }
    let trials = summaries.first().map_or(0, |s| s.ratio.n);
    let _ = writeln!(
        out,
        "\nCosts: mean ± standard deviation over {trials} trials. Ratios and transfers: mean ± \
         half-width of the 95% confidence interval (1.96·sd/√n); \"with / without\" is the ratio \
         per trial on the same scenario, \"bound\" the lower bound of baton_sim::generate. \
         Latency: wall-clock time of the planner per request, pooled over the runs."
    );
    let invalid: usize = summaries.iter().map(|s| s.invalid).sum();
    let timed_out: usize = summaries.iter().map(|s| s.timed_out).sum();
    if invalid + timed_out > 0 {
        let _ = writeln!(
            out,
            "\n**{invalid} runs had an invalid history and {timed_out} timed out.**"
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9 * a.abs().max(b.abs()).max(1.0)
    }

    fn result(items: usize, trial: usize, transfers: bool, cost: f64) -> RunResult {
        RunResult {
            spec: RunSpec {
                items,
                trial,
                seed: trial_seed(1, items, trial),
                transfers,
            },
            cost,
            distance: cost - 4.0,
            lateness: 0.0,
            late_items: 0,
            transfers_made: if transfers { trial + 1 } else { 0 },
            delivered: items,
            lower_bound: 50.0,
            planning_seconds: 0.003,
            latencies_us: vec![1000.0, 2000.0],
            valid: true,
            violations: 0,
            timed_out: false,
        }
    }

    #[test]
    fn statistics_on_known_numbers() {
        let xs = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        assert!(close(mean(&xs), 5.0));
        // Σ(x − 5)² = 32, over n − 1 = 7.
        assert!(close(std_dev(&xs), (32.0f64 / 7.0).sqrt()));
        let e = Estimate::of(&xs);
        assert_eq!(e.n, 8);
        assert!(close(e.ci95, 1.96 * (32.0f64 / 7.0).sqrt() / 8f64.sqrt()));
        assert_eq!(Estimate::of(&[3.0]).std, 0.0);
        assert_eq!(Estimate::of(&[]), Estimate::default());
        let hundred: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&hundred, 0.99), 99.0);
        assert_eq!(percentile(&hundred, 1.0), 100.0);
        assert_eq!(percentile(&hundred, 0.5), 50.0);
        assert_eq!(percentile(&[7.0, 1.0], 0.99), 7.0);
        assert_eq!(percentile(&[], 0.99), 0.0);
    }

    #[test]
    fn the_ratio_is_paired_per_trial() {
        // Trial 0 halves the cost, trial 1 keeps it: a ratio of means would give 0.6.
        let rs = vec![
            result(10, 0, true, 100.0),
            result(10, 0, false, 200.0),
            result(10, 1, true, 50.0),
            result(10, 1, false, 50.0),
        ];
        let s = &summarize(&rs)[0];
        assert_eq!(s.items, 10);
        assert!(close(s.ratio.mean, 0.75));
        assert!(close(s.ratio.std, (0.125f64).sqrt()));
        assert!(close(s.ratio.ci95, 1.96 * 0.125f64.sqrt() / 2f64.sqrt()));
        assert!(close(s.cost_with.mean, 75.0));
        assert!(close(s.cost_without.mean, 125.0));
        assert!(close(s.transfers.mean, 1.5));
        assert!(close(s.bound_with.mean, 1.5));
        assert!(close(s.lower_bound.mean, 50.0));
        assert_eq!(s.lower_bound.n, 2);
        assert!(close(s.latency_with.mean_us, 1500.0));
        assert!(close(s.latency_with.p99_us, 2000.0));
        assert_eq!((s.invalid, s.timed_out), (0, 0));
        let text = table(&summarize(&rs));
        assert!(text.contains("| 10 | 75.0 ± 35.4 | 125.0 ± 106.1 | 0.750 ± 0.490 |"));
        assert!(text.contains("1.5 ms, 2.0 ms"));
        assert!(!text.contains("invalid history"));
    }

    #[test]
    fn csv_rows_follow_the_header() {
        let r = result(20, 3, true, 123.5);
        assert_eq!(
            csv_row(&r),
            format!(
                "20,3,{},on,123.5,119.5,0,0,4,20,50,0.003,1500,2000,2000,true,false",
                r.spec.seed
            )
        );
        let text = csv(&[r.clone(), result(20, 3, false, 130.0)]);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], CSV_HEADER);
        let columns = CSV_HEADER.split(',').count();
        assert_eq!(columns, 17);
        assert!(lines.iter().all(|l| l.split(',').count() == columns));
        assert!(lines[2].contains(",off,130,"));
    }

    #[test]
    fn both_arms_share_a_seed_and_seeds_differ_across_trials() {
        let exp = Fig6 {
            sizes: vec![10, 20],
            trials: 3,
            ..Fig6::paper()
        };
        let runs = exp.runs();
        assert_eq!(runs.len(), 12);
        for pair in runs.chunks(2) {
            assert_eq!(pair[0].seed, pair[1].seed);
            assert!(pair[0].transfers && !pair[1].transfers);
        }
        let mut seeds: Vec<u64> = runs.iter().map(|r| r.seed).collect();
        seeds.dedup();
        assert_eq!(seeds.len(), 6);
        assert_eq!(Fig6::paper().sizes.last(), Some(&240));
        assert_eq!(latency_text(250.4), "250 µs");
        assert_eq!(latency_text(2500.0), "2.5 ms");
    }

    #[test]
    fn runs_in_sequence_give_the_same_results_as_runs_in_parallel() {
        let exp = Fig6 {
            sizes: vec![12],
            trials: 2,
            robots: 6,
            ..Fig6::paper()
        };
        let (par, _) = run_all(&exp, 2, &|_| {}).unwrap();
        let seq_exp = Fig6 {
            sequential: true,
            ..exp.clone()
        };
        let (seq, _) = run_all(&seq_exp, 2, &|_| {}).unwrap();
        let key = |r: &RunResult| (r.spec, r.cost, r.transfers_made, r.delivered, r.valid);
        assert_eq!(par.len(), 4);
        assert_eq!(
            par.iter().map(key).collect::<Vec<_>>(),
            seq.iter().map(key).collect::<Vec<_>>()
        );
    }

    #[test]
    fn small_runs_are_valid_and_come_back_in_order() {
        let exp = Fig6 {
            sizes: vec![6, 4],
            trials: 2,
            robots: 4,
            ..Fig6::paper()
        };
        let count = std::sync::atomic::AtomicUsize::new(0);
        let (results, wall) = run_all(&exp, 2, &|_| {
            count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(count.into_inner(), 8);
        assert!(wall >= 0.0);
        let specs: Vec<RunSpec> = results.iter().map(|r| r.spec).collect();
        assert_eq!(specs, exp.runs());
        for r in &results {
            assert!(r.valid && !r.timed_out, "{r:?}");
            assert_eq!(r.delivered, r.spec.items);
            assert_eq!(r.latencies_us.len(), r.spec.items);
            assert!(r.cost + 1e-9 >= r.lower_bound, "{r:?}");
            if !r.spec.transfers {
                assert_eq!(r.transfers_made, 0);
            }
        }
        let sums = summarize(&results);
        assert_eq!(sums.iter().map(|s| s.items).collect::<Vec<_>>(), [6, 4]);
    }
}
