//! `baton experiment`: the paper's experiments, issue 22's building study (in
//! `experiment_building.rs`) and issue 21's latency against the fleet size (`scale`, in
//! `scale.rs`). `fig6` runs Section VI-B online (and, with
//! `--offline`, offline and improved), with and without transfers, on paired scenarios, under
//! either reading of the window; the work (runs, statistics, CSV, tables) is
//! `baton_sim::experiment`'s and the figures `baton_sim::plot`'s, so this file only parses
//! arguments, shows progress and writes the files.

use crate::solve::budget;
use crate::Outcome;
use anyhow::{bail, Context};
use baton::improve::Budget;
use baton_sim::experiment::{
    csv, offline_table, run_all, summarize, table, Fig6, RunResult, SizeSummary,
};
use baton_sim::plot::{draw_pngs, draw_svgs};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The experiments.
#[derive(Debug, Subcommand)]
pub enum Experiment {
    /// The paper's Fig. 6: mean cost against the number of items on the 30×30 grid, online,
    /// with and without transfers (the same scenarios for both), every history re-checked.
    /// With --offline also planned with every request known at 0, and with --improve that
    /// plan improved. Writes results.csv, summary.md, fig6.png/.svg and transfers.png/.svg
    /// (with --offline also offline.png/.svg and ratios.png/.svg) into --out.
    Fig6(Fig6Args),
    /// The building study (issue 22): paired online runs with and without transfers on the
    /// generated office tower and the imported Open-RMF office graph, across fleet mixes (all
    /// robots free, one in four, one, none; the others bound to their floor or wing) and hard
    /// and soft windows, every history re-checked. Writes results.csv, summary.md and
    /// building-delivered/building-cost .png/.svg into --out (docs/building.md).
    Building(crate::experiment_building::BuildingArgs),
    /// Issue 21's scale experiment: latency per request against the fleet size (80 … 1000
    /// robots, 3 items each) at constant density (the grid's side grown with the square root of
    /// the fleet) and on the fixed 30×30 grid, with and without transfers, every history
    /// re-checked. Writes scale.csv, scale.md and scale.png/.svg into --out.
    Scale(crate::scale::ScaleArgs),
}

/// Arguments of `baton experiment fig6`.
#[derive(Debug, Args)]
pub struct Fig6Args {
    /// Trials per size (the paper: 50).
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u32).range(1..))]
    trials: u32,
    /// Numbers of items, comma-separated (default: 20,40,…,240 as in the paper).
    #[arg(long, value_delimiter = ',', value_name = "N,N,…",
          value_parser = clap::value_parser!(u32).range(1..))]
    items: Vec<u32>,
    /// Robots in every scenario (the paper: 80).
    #[arg(long, default_value_t = 80, value_parser = clap::value_parser!(u32).range(1..))]
    robots: u32,
    /// Worker threads (default: one per available core).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    jobs: Option<u32>,
    /// One run at a time, its planner's transfer bids on all the worker threads: the
    /// per-request latency of a planner with the machine to itself (the default runs one run
    /// per thread, for the shortest wall time; costs are the same either way).
    #[arg(long)]
    sequential: bool,
    /// Directory for the results (created if missing).
    #[arg(long, short, default_value = "out/fig6")]
    out: PathBuf,
    /// Base seed: each trial's scenario seed is derived from it, the size and the trial.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Idle-time schedule improvement in every run: ruin-and-recreate iterations per simulated
    /// minute (60 time units), between requests; 0 (default) is the paper's planner.
    #[arg(long, value_name = "N", default_value_t = 0.0)]
    improve_per_minute: f64,
    /// What the ten-minute window bounds: the paper says "a small time window of ten minutes
    /// for delivery", "informed of each request half an hour before the time window begins".
    #[arg(long, value_enum, default_value_t)]
    window: crate::window::Window,
    /// Also plan every trial offline, every request known at time 0 (`baton solve`: one
    /// auction), with and without transfers; each plan is checked with the plan rules.
    #[arg(long)]
    offline: bool,
    /// Also improve each offline plan by ruin and recreate for this many seconds (the strong
    /// baseline without transfers, and the same with them); depends on the machine's speed.
    #[arg(
        long,
        value_name = "SECONDS",
        requires = "offline",
        conflicts_with = "improve_iterations"
    )]
    improve: Option<f64>,
    /// Improve each offline plan for this many iterations instead (reproducible).
    #[arg(long, value_name = "N", requires = "offline")]
    improve_iterations: Option<u64>,
}

/// Runs `baton experiment`.
pub fn run(e: Experiment) -> Outcome {
    match e {
        Experiment::Fig6(args) => fig6(args),
        Experiment::Building(args) => crate::experiment_building::run(args),
        Experiment::Scale(args) => crate::scale::run(args),
    }
}

fn fig6(args: Fig6Args) -> Outcome {
    let exp = experiment_of(&args)?;
    let jobs = match args.jobs {
        Some(j) => j as usize,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    std::fs::create_dir_all(&args.out).with_context(|| {
        format!(
            "cannot create the output directory `{}`",
            args.out.display()
        )
    })?;
    let total = exp.runs().len();
    eprintln!(
        "fig6: {} sizes × {} trials × {} arms = {total} runs, {} robots, {jobs} threads",
        exp.sizes.len(),
        exp.trials,
        total / (exp.sizes.len() * exp.trials).max(1),
        exp.robots
    );
    let bar = progress_bar(total);
    let invalid = AtomicUsize::new(0);
    let (results, wall) = run_all(&exp, jobs, &|r| {
        if !r.valid || r.timed_out {
            let n = invalid.fetch_add(1, Ordering::Relaxed) + 1;
            bar.set_message(format!("({n} invalid or timed out)"));
        }
        bar.inc(1);
    })?;
    bar.finish_and_clear();

    let bad: Vec<String> = results
        .iter()
        .filter(|r| !r.valid || r.timed_out)
        .map(failure)
        .collect();
    let header = header(&exp, total, wall, jobs, bad.len());
    let summaries = summarize(&results);
    let tables = format!("{}{}", table(&summaries), offline_section(&summaries));
    write(&args.out.join("results.csv"), &csv(&results))?;
    let mut md = format!(
        "# Fig. 6, window: {}\n\n{header}\n{tables}",
        exp.reading.name()
    );
    if !bad.is_empty() {
        md.push_str("\nRuns that failed:\n\n");
        for b in &bad {
            md.push_str(&format!("- {b}\n"));
        }
    }
    write(&args.out.join("summary.md"), &md)?;
    print!("{header}\n{tables}");
    for b in &bad {
        eprintln!("  {b}");
    }
    write_figures(&summaries, &args.out)?;
    Ok(crate::exit_code(bad.is_empty()))
}

/// The experiment the arguments ask for.
fn experiment_of(args: &Fig6Args) -> anyhow::Result<Fig6> {
    let mut exp = Fig6::paper();
    exp.trials = args.trials as usize;
    exp.robots = args.robots as usize;
    exp.base_seed = args.seed;
    exp.sim.improve_per_minute = args.improve_per_minute;
    exp.sequential = args.sequential;
    exp.reading = args.window.into();
    exp.offline = args.offline;
    exp.improve = budget(args.improve, args.improve_iterations)?;
    if !args.items.is_empty() {
        exp.sizes = args.items.iter().map(|&n| n as usize).collect();
    }
    for (i, n) in exp.sizes.iter().enumerate() {
        if exp.sizes[..i].contains(n) {
            bail!("--items lists {n} twice");
        }
    }
    Ok(exp)
}

/// The progress bar of an experiment of `total` runs, on stderr.
pub(crate) fn progress_bar(total: usize) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} runs, ETA {eta} {msg}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}

/// One failed run, for the list under the tables.
fn failure(r: &RunResult) -> String {
    format!(
        "items {} trial {} (seed {}) {} transfers {}: {}{}",
        r.spec.items,
        r.spec.trial,
        r.spec.seed,
        r.spec.mode.name(),
        if r.spec.transfers { "on" } else { "off" },
        if r.valid {
            String::new()
        } else {
            format!("{} violations", r.violations)
        },
        if r.timed_out { " timed out" } else { "" },
    )
}

/// The line above the tables: what ran, how long it took, and whether every result is valid.
fn header(exp: &Fig6, total: usize, wall: f64, jobs: usize, bad: usize) -> String {
    let verdict = match (bad, exp.offline) {
        (0, false) => "every history valid".to_string(),
        (0, true) => "every history and plan valid".to_string(),
        (n, _) => format!("{n} runs invalid or timed out"),
    };
    let mut extra = String::new();
    if exp.sim.improve_per_minute > 0.0 {
        extra += &format!(
            ", idle-time improvement {} iterations per simulated minute",
            exp.sim.improve_per_minute
        );
    }
    let arms = match (exp.offline, exp.improve) {
        (false, _) => "with/without transfers".to_string(),
        (true, None) => "online/offline × with/without transfers".to_string(),
        (true, Some(b)) => format!(
            "online/offline/offline improved ({}) × with/without transfers",
            match b {
                Budget::Iterations(n) => format!("{n} iterations"),
                Budget::Time(d) => format!("{} s", d.as_secs_f64()),
            }
        ),
    };
    format!(
        "{total} runs ({} sizes × {} trials × {arms}, {} robots, window {}, base seed {}{extra}) \
         in {wall:.1} s on {jobs} threads; {verdict}.\n",
        exp.sizes.len(),
        exp.trials,
        exp.robots,
        exp.reading.name(),
        exp.base_seed
    )
}

/// The offline tables under a heading, or nothing when no run was offline.
fn offline_section(summaries: &[SizeSummary]) -> String {
    let t = offline_table(summaries);
    if t.is_empty() {
        t
    } else {
        format!("\n## Offline\n\n{t}")
    }
}

/// Every figure, SVG and PNG; names what it wrote on stderr.
fn write_figures(summaries: &[SizeSummary], out: &Path) -> anyhow::Result<()> {
    let mut written = draw_svgs(summaries, out)?;
    let png = draw_pngs(summaries, out);
    if let Ok(pngs) = &png {
        written.extend(pngs.iter().cloned());
    }
    let mut names = vec!["results.csv".to_string(), "summary.md".to_string()];
    names.extend(
        written
            .iter()
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned())),
    );
    eprintln!("wrote {} into {}", names.join(", "), out.display());
    png?;
    Ok(())
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write `{}`", path.display()))
}
