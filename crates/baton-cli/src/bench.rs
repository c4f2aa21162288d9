//! `baton bench`: the planner on public benchmark instances against published results. The
//! runs, tables and CSV are `baton_sim::bench`'s; this file finds the instance files and the
//! reference table, shows progress and writes the outputs.

use crate::import::{instance_name, load};
use crate::Outcome;
use anyhow::{anyhow, Context};
use baton_sim::bench::{
    lilim_csv, lilim_table, par_map, pdpt_csv, pdpt_table, read_best_known, read_published,
    run_lilim, run_pdpt,
};
use baton_sim::{lilim, pdpt};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum Bench {
    /// Li & Lim PDPTW: every instance (`*.txt`) in DIR, planned offline without transfers
    /// (PDPTW has none), checked, and compared with `best-known.csv` (vehicles first, then
    /// distance). Prints a table, writes one CSV row per instance with --out.
    Lilim(LilimArgs),
    /// PDPT with transfer stations: every instance under DIR (recursively, except `Results/`),
    /// planned offline with and without transfers, checked, and compared with
    /// `best-published.csv`. Prints one row per group, writes one CSV row per instance with --out.
    Pdpt(PdptArgs),
}

/// Arguments of `baton bench lilim`.
#[derive(Debug, Args)]
pub struct LilimArgs {
    /// The folder of instance files (e.g. bench/data/li-lim/pdp_100).
    dir: PathBuf,
    /// Write one CSV row per instance here.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// The best-known table (default: `best-known.csv` in DIR or a folder above it).
    #[arg(long)]
    best: Option<PathBuf>,
    /// Also allow hand-overs (transfer and joint bids). PDPTW forbids them, so the default is
    /// without; each costs a prohibitive price in the imported scenario anyway.
    #[arg(long)]
    transfers: bool,
    /// Improve each plan with the schedule improver for this many seconds (wall clock).
    #[arg(long, value_name = "SECONDS", conflicts_with = "improve_iterations")]
    improve: Option<f64>,
    /// Improve each plan for this many ruin-and-recreate iterations instead (reproducible).
    #[arg(long, value_name = "N")]
    improve_iterations: Option<u64>,
    /// Instances planned at once (default 1, so the seconds are not shared).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    jobs: u32,
}

/// Arguments of `baton bench pdpt`.
#[derive(Debug, Args)]
pub struct PdptArgs {
    /// The folder of instances, searched recursively (e.g. bench/data/pdpt).
    dir: PathBuf,
    /// Write one CSV row per instance here.
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// The published results (default: `best-published.csv` in DIR or a folder above it).
    #[arg(long)]
    best: Option<PathBuf>,
    /// Improve each plan with the schedule improver for this many seconds (wall clock).
    #[arg(long, value_name = "SECONDS", conflicts_with = "improve_iterations")]
    improve: Option<f64>,
    /// Improve each plan for this many ruin-and-recreate iterations instead (reproducible).
    #[arg(long, value_name = "N")]
    improve_iterations: Option<u64>,
    /// Instances planned at once (default 1, so the seconds are not shared).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    jobs: u32,
}

/// Runs `baton bench`.
pub fn run(b: Bench) -> Outcome {
    match b {
        Bench::Lilim(args) => bench_lilim(args),
        Bench::Pdpt(args) => bench_pdpt(args),
    }
}

fn bench_lilim(args: LilimArgs) -> Outcome {
    let files = instance_files(&args.dir, false)?;
    let best = match reference(&args.dir, args.best.as_deref(), "best-known.csv")? {
        Some((path, text)) => {
            read_best_known(&text).map_err(|e| anyhow!("`{}` is {e}", path.display()))?
        }
        None => HashMap::new(),
    };
    let mut inputs = Vec::with_capacity(files.len());
    for f in &files {
        inputs.push((instance_name(f), load(f, lilim::import)?));
    }
    eprintln!(
        "bench lilim: {} instances, transfers {}, {} thread{}",
        inputs.len(),
        if args.transfers { "on" } else { "off" },
        args.jobs,
        if args.jobs == 1 { "" } else { "s" }
    );
    let budget = crate::solve::budget(args.improve, args.improve_iterations)?;
    let bar = progress(inputs.len());
    let rows = par_map(
        args.jobs as usize,
        &inputs,
        |(name, sc)| run_lilim(name, sc, args.transfers, best.get(name).cloned(), budget),
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    print!("{}", lilim_table(&rows));
    if let Some(out) = &args.out {
        write(out, &lilim_csv(&rows))?;
        eprintln!("wrote {}", out.display());
    }
    let broken = rows.iter().filter(|r| r.outcome.violations > 0).count();
    Ok(verdict(broken))
}

fn bench_pdpt(args: PdptArgs) -> Outcome {
    let files = instance_files(&args.dir, true)?;
    let best = match reference(&args.dir, args.best.as_deref(), "best-published.csv")? {
        Some((path, text)) => {
            read_published(&text).map_err(|e| anyhow!("`{}` is {e}", path.display()))?
        }
        None => HashMap::new(),
    };
    let mut inputs = Vec::with_capacity(files.len());
    for f in &files {
        let group = f
            .parent()
            .and_then(Path::file_name)
            .map_or(String::new(), |g| g.to_string_lossy().into_owned());
        inputs.push((instance_name(f), group, load(f, pdpt::import)?));
    }
    eprintln!(
        "bench pdpt: {} instances, each with and without transfers, {} thread{}",
        inputs.len(),
        args.jobs,
        if args.jobs == 1 { "" } else { "s" }
    );
    let budget = crate::solve::budget(args.improve, args.improve_iterations)?;
    let bar = progress(inputs.len());
    let rows = par_map(
        args.jobs as usize,
        &inputs,
        |(name, group, sc)| run_pdpt(name, group, sc, best.get(name).cloned(), budget),
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    print!("{}", pdpt_table(&rows));
    if let Some(out) = &args.out {
        write(out, &pdpt_csv(&rows))?;
        eprintln!("wrote {}", out.display());
    }
    let broken = rows
        .iter()
        .filter(|r| r.with.violations + r.without.violations > 0)
        .count();
    Ok(verdict(broken))
}

/// Exit 1 when the checker rejected any plan (a planner bug, not a hard instance).
fn verdict(broken: usize) -> ExitCode {
    if broken > 0 {
        eprintln!("{broken} instance(s) with plans the checker rejects");
    }
    crate::exit_code(broken == 0)
}

fn progress(n: usize) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(n as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} instances")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar
}

/// The reference table: `given`, else `name` in `dir` or one of the three folders above it.
/// `None` (with a note) when there is none: the bench still runs, without gaps.
fn reference(
    dir: &Path,
    given: Option<&Path>,
    name: &str,
) -> anyhow::Result<Option<(PathBuf, String)>> {
    let path = match given {
        Some(p) => Some(p.to_path_buf()),
        None => dir
            .ancestors()
            .take(4)
            .map(|d| d.join(name))
            .find(|p| p.is_file()),
    };
    let Some(path) = path else {
        eprintln!(
            "note: no {name} in or above `{}`; gaps are not computed",
            dir.display()
        );
        return Ok(None);
    };
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read `{}`", path.display()))?;
    Ok(Some((path, text)))
}

/// The `*.txt` files of `dir` (and below, skipping `Results` folders, when `recursive`),
/// in natural order (`R5` before `R10`).
fn instance_files(dir: &Path, recursive: bool) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        let entries = std::fs::read_dir(&d)
            .with_context(|| format!("cannot read the folder `{}`", d.display()))?;
        for e in entries {
            let path = e
                .with_context(|| format!("cannot read the folder `{}`", d.display()))?
                .path();
            if path.is_dir() {
                if recursive && path.file_name().is_some_and(|n| n != "Results") {
                    todo.push(path);
                }
            } else if path.extension().is_some_and(|x| x == "txt") {
                out.push(path);
            }
        }
    }
    if out.is_empty() {
        return Err(anyhow!("no instance files (*.txt) in `{}`", dir.display()));
    }
    out.sort_by_cached_key(|p| natural_key(&p.to_string_lossy()));
    Ok(out)
}

/// A sort key that compares runs of digits as numbers.
fn natural_key(s: &str) -> Vec<(String, u64)> {
    let mut key = Vec::new();
    let mut text = String::new();
    let mut digits = String::new();
    for c in s.chars() {
        if c.is_ascii_digit() {
            digits.push(c);
        } else {
            if !digits.is_empty() {
                key.push((
                    std::mem::take(&mut text),
                    digits.parse().unwrap_or(u64::MAX),
                ));
                digits.clear();
            }
            text.push(c);
        }
    }
    key.push((text, digits.parse().unwrap_or(0)));
    key
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write `{}`", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order_compares_numbers() {
        let mut names = vec!["PDPT-R10-K2", "PDPT-R5-K2", "lc101", "lc2", "PDPT-R5-K10"];
        names.sort_by_key(|s| natural_key(s));
        assert_eq!(
            names,
            vec!["PDPT-R5-K2", "PDPT-R5-K10", "PDPT-R10-K2", "lc2", "lc101"]
        );
    }
}
