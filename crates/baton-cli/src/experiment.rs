//! `baton experiment`: the paper's experiments. `fig6` runs Section VI-B online, with and without
//! transfers, on paired scenarios; the work (runs, statistics, CSV, table) is
//! `baton_sim::experiment`'s and the figures `baton_sim::plot`'s, so this file only parses
//! arguments, shows progress and writes the files.

use crate::Outcome;
use anyhow::{bail, Context};
use baton_sim::experiment::{csv, run_all, summarize, table, Fig6};
use baton_sim::plot::{draw_pngs, draw_svgs};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The experiments.
#[derive(Debug, Subcommand)]
pub enum Experiment {
    /// The paper's Fig. 6: mean cost against the number of items on the 30×30 grid, online,
    /// with and without transfers (the same scenarios for both), every history re-checked.
    /// Writes results.csv, summary.md, fig6.png/.svg and transfers.png/.svg into --out.
    Fig6(Fig6Args),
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
}

/// Runs `baton experiment`.
pub fn run(e: Experiment) -> Outcome {
    match e {
        Experiment::Fig6(args) => fig6(args),
    }
}

fn fig6(args: Fig6Args) -> Outcome {
    let mut exp = Fig6::paper();
    exp.trials = args.trials as usize;
    exp.robots = args.robots as usize;
    exp.base_seed = args.seed;
    exp.sim.improve_per_minute = args.improve_per_minute;
    exp.sequential = args.sequential;
    if !args.items.is_empty() {
        exp.sizes = args.items.iter().map(|&n| n as usize).collect();
    }
    let mut seen = Vec::new();
    for &n in &exp.sizes {
        if seen.contains(&n) {
            bail!("--items lists {n} twice");
        }
        seen.push(n);
    }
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

    let total = exp.sizes.len() * exp.trials * 2;
    eprintln!(
        "fig6: {} sizes × {} trials × 2 arms = {total} runs, {} robots, {jobs} threads",
        exp.sizes.len(),
        exp.trials,
        exp.robots
    );
    let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} runs, ETA {eta} {msg}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    let invalid = AtomicUsize::new(0);
    let (results, wall) = run_all(&exp, jobs, &|r| {
        if !r.valid || r.timed_out {
            let n = invalid.fetch_add(1, Ordering::Relaxed) + 1;
            bar.set_message(format!("({n} invalid or timed out)"));
        }
        bar.inc(1);
    })?;
    bar.finish_and_clear();

    let summaries = summarize(&results);
    let tab = table(&summaries);
    let bad: Vec<String> = results
        .iter()
        .filter(|r| !r.valid || r.timed_out)
        .map(|r| {
            format!(
                "items {} trial {} (seed {}) transfers {}: {}{}",
                r.spec.items,
                r.spec.trial,
                r.spec.seed,
                if r.spec.transfers { "on" } else { "off" },
                if r.valid {
                    String::new()
                } else {
                    format!("{} violations", r.violations)
                },
                if r.timed_out { " timed out" } else { "" },
            )
        })
        .collect();
    let verdict = if bad.is_empty() {
        "every history valid".to_string()
    } else {
        format!("{} runs invalid or timed out", bad.len())
    };
    let improving = if exp.sim.improve_per_minute > 0.0 {
        format!(
            ", idle-time improvement {} iterations per simulated minute",
            exp.sim.improve_per_minute
        )
    } else {
        String::new()
    };
    let header = format!(
        "{total} runs ({} sizes × {} trials × with/without transfers, {} robots, base seed {}{improving}) \
         in {wall:.1} s on {jobs} threads; {verdict}.\n",
        exp.sizes.len(),
        exp.trials,
        exp.robots,
        exp.base_seed
    );
    write(&args.out.join("results.csv"), &csv(&results))?;
    let mut md = format!("# Fig. 6, online\n\n{header}\n{tab}");
    if !bad.is_empty() {
        md.push_str("\nRuns that failed:\n\n");
        for b in &bad {
            md.push_str(&format!("- {b}\n"));
        }
    }
    write(&args.out.join("summary.md"), &md)?;
    print!("{header}\n{tab}");
    for b in &bad {
        eprintln!("  {b}");
    }
    let mut written = draw_svgs(&summaries, &args.out)?;
    let png = draw_pngs(&summaries, &args.out);
    if let Ok(pngs) = &png {
        written.extend(pngs.iter().cloned());
    }
    let mut names = vec!["results.csv".to_string(), "summary.md".to_string()];
    names.extend(
        written
            .iter()
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned())),
    );
    eprintln!("wrote {} into {}", names.join(", "), args.out.display());
    png?;
    Ok(if bad.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write `{}`", path.display()))
}
