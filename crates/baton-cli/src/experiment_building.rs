//! `baton experiment building`: the building study of issue 22 (`baton_sim::building_study`):
//! paired online runs with and without transfers on the generated tower and the imported
//! Open-RMF office graph, across fleet mixes and both window kinds, every history re-checked.
//! This file parses arguments, shows progress and writes the files; the work is the library's.

use crate::Outcome;
use anyhow::{anyhow, bail, Context};
use baton::format::write_scenario;
use baton_sim::building_study::{
    csv, read_csv, run_all, summarize, table, windows_name, Mix, RunResult, Study,
};
use baton_sim::plot::{draw_building_pngs, draw_building_svgs};
use baton_sim::rmf;
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Arguments of `baton experiment building`.
#[derive(Debug, Args)]
pub struct BuildingArgs {
    /// Trials per cell (each a new scenario, planned with and without transfers).
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..))]
    trials: u32,
    /// Base seed: each trial's scenario seed is derived from it, the site and the trial.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Tower floors.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=50))]
    floors: u32,
    /// Tower robots; robot i lives on floor i mod F.
    #[arg(long, default_value_t = 12, value_parser = clap::value_parser!(u32).range(1..=500))]
    robots: u32,
    /// Items (requests) per scenario, on both sites.
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(u32).range(1..=5000))]
    items: u32,
    /// Robots on the office graph.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=100))]
    office_robots: u32,
    /// The Open-RMF navigation graph of the office site.
    #[arg(
        long,
        value_name = "FILE",
        default_value = "bench/data/rmf/office_nav.yaml"
    )]
    rmf: PathBuf,
    /// Run the tower only.
    #[arg(long)]
    no_office: bool,
    /// Worker threads (default: one per available core).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    jobs: Option<u32>,
    /// Directory for the results (created if missing).
    #[arg(long, short, default_value = "out/building")]
    out: PathBuf,
    /// Also write every trial's scenario into this directory, one `baton-scenario/1` file per
    /// cell and trial (`office-none-hard-0.json`, …), for other solvers
    /// (bench/ortools_building.py). A soft-window tower file with no lift robot does not read
    /// back: its cross-floor items can be carried by no one, which the reader refuses.
    #[arg(long, value_name = "DIR")]
    scenarios: Option<PathBuf>,
    /// Write the scenarios (--scenarios) and stop: run nothing.
    #[arg(long, requires = "scenarios")]
    scenarios_only: bool,
    /// Run nothing: read the runs from a results.csv this command wrote, and print the table
    /// and draw the figures again (into --out).
    #[arg(long, value_name = "FILE", conflicts_with = "scenarios")]
    from_csv: Option<PathBuf>,
}

/// Runs `baton experiment building`.
pub fn run(args: BuildingArgs) -> Outcome {
    std::fs::create_dir_all(&args.out).with_context(|| {
        format!(
            "cannot create the output directory `{}`",
            args.out.display()
        )
    })?;
    if let Some(file) = &args.from_csv {
        let text = std::fs::read_to_string(file)
            .with_context(|| format!("cannot read `{}`", file.display()))?;
        let results = read_csv(&text).map_err(|e| anyhow!("`{}`: {e}", file.display()))?;
        let header = format!(
            "{} runs read from `{}` (not run again).\n",
            results.len(),
            file.display()
        );
        return report(&results, header, &args.out, false);
    }
    let study = study_of(&args)?;
    let jobs = match args.jobs {
        Some(j) => j as usize,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    if let Some(dir) = &args.scenarios {
        write_scenarios(&study, dir)?;
        if args.scenarios_only {
            eprintln!("wrote the scenarios into {}", dir.display());
            return Ok(ExitCode::SUCCESS);
        }
    }
    let total = study.runs().len();
    eprintln!(
        "building: {} cells × {} trials × 2 arms = {total} runs, {jobs} threads",
        study.cells().len(),
        study.trials
    );
    let bar = crate::experiment::progress_bar(total);
    let invalid = AtomicUsize::new(0);
    let (results, wall) = run_all(&study, jobs, &|r| {
        if !r.valid || r.timed_out {
            let n = invalid.fetch_add(1, Ordering::Relaxed) + 1;
            bar.set_message(format!("({n} invalid or timed out)"));
        }
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    let bad = results.iter().filter(|r| !r.valid || r.timed_out).count();
    let header = header(&study, total, wall, jobs, bad);
    report(&results, header, &args.out, true)
}

/// Prints the table and writes summary.md (and results.csv when `csv_too`) and the figures
/// into `out`; exit code 1 when any run was invalid or timed out.
fn report(results: &[RunResult], header: String, out: &Path, csv_too: bool) -> Outcome {
    let bad: Vec<String> = results
        .iter()
        .filter(|r| !r.valid || r.timed_out)
        .map(failure)
        .collect();
    let summaries = summarize(results);
    let tables = table(&summaries);
    let mut names = vec!["summary.md".to_string()];
    if csv_too {
        write(&out.join("results.csv"), &csv(results))?;
        names.insert(0, "results.csv".into());
    }
    let mut md = format!("# Building study\n\n{header}\n{tables}");
    if !bad.is_empty() {
        md.push_str("\nRuns that failed:\n\n");
        for b in &bad {
            md.push_str(&format!("- {b}\n"));
        }
    }
    write(&out.join("summary.md"), &md)?;
    print!("{header}\n{tables}");
    for b in &bad {
        eprintln!("  {b}");
    }
    let mut written = draw_building_svgs(&summaries, out)?;
    let png = draw_building_pngs(&summaries, out);
    if let Ok(p) = &png {
        written.extend(p.iter().cloned());
    }
    names.extend(
        written
            .iter()
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned())),
    );
    eprintln!("wrote {} into {}", names.join(", "), out.display());
    png?;
    Ok(crate::exit_code(bad.is_empty()))
}

/// The study the arguments ask for.
fn study_of(a: &BuildingArgs) -> anyhow::Result<Study> {
    let mut s = Study::new();
    s.trials = a.trials as usize;
    s.base_seed = a.seed;
    s.floors = a.floors as usize;
    s.robots = a.robots as usize;
    s.items = a.items as usize;
    if s.floors < 2 {
        bail!("--floors is 1: the study needs at least two floors to have cross-floor items");
    }
    if !a.no_office {
        let text = std::fs::read_to_string(&a.rmf).with_context(|| {
            format!(
                "cannot read the office graph `{}` (run from the repository root, pass --rmf \
                 FILE, or --no-office)",
                a.rmf.display()
            )
        })?;
        let base =
            rmf::import_default(&text).map_err(|e| anyhow!("`{}` is {e}", a.rmf.display()))?;
        s.office = Some((base, a.office_robots as usize));
        // With fewer than eight robots one in four is one: do not run it twice.
        if a.office_robots >= 8 {
            s.office_mixes = Mix::ALL.to_vec();
        }
    }
    Ok(s)
}

/// One failed run, for the list under the table.
fn failure(r: &RunResult) -> String {
    let s = &r.spec;
    format!(
        "{} {} {} trial {} (seed {}) transfers {}: {} violations{} {}",
        s.cell.site.name(),
        s.cell.mix.name(),
        windows_name(s.cell.windows),
        s.trial,
        s.seed,
        if s.transfers { "on" } else { "off" },
        r.violations,
        if r.timed_out { ", timed out" } else { "" },
        r.first_violations.join("; "),
    )
}

/// The line above the table: what ran, how long it took, whether every history is valid.
fn header(s: &Study, total: usize, wall: f64, jobs: usize, bad: usize) -> String {
    let verdict = if bad == 0 {
        "every history valid".to_string()
    } else {
        format!("{bad} runs invalid or timed out")
    };
    let office = match &s.office {
        Some((_, robots)) => format!("; office graph: {robots} robots, {} items", s.items),
        None => String::new(),
    };
    format!(
        "{total} runs ({} cells × {} trials × with/without transfers; tower: {} floors, {} \
         robots, {} items{office}; base seed {}) in {wall:.1} s on {jobs} threads; {verdict}.\n",
        s.cells().len(),
        s.trials,
        s.floors,
        s.robots,
        s.items,
        s.base_seed
    )
}

/// Every trial's scenario (the with-transfers run's; both arms plan the same) into `dir`.
fn write_scenarios(study: &Study, dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the directory `{}`", dir.display()))?;
    for spec in study.runs().iter().filter(|s| s.transfers) {
        let c = spec.cell;
        let name = format!(
            "{}-{}-{}-{}.json",
            c.site.name(),
            c.mix.name(),
            windows_name(c.windows),
            spec.trial
        );
        write(&dir.join(name), &write_scenario(&study.scenario(spec)))?;
    }
    Ok(())
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write `{}`", path.display()))
}
