//! `baton experiment scale`: issue 21's latency experiment. Parses the flags, shows progress
//! and writes the files; the runs, the CSV and the table are
//! `baton_sim::experiment::scale`'s and the figure `baton_sim::plot`'s.

use crate::Outcome;
use anyhow::{bail, Context};
use baton::units::Time;
use baton_sim::experiment::latency_text;
use baton_sim::experiment::scale::{
    run_scale, scale_csv, scale_table, summarize_scale, Scale, ScaleMap, ScaleResult,
};
use baton_sim::plot::{draw_scale_png, draw_scale_svg};
use clap::Args;
use std::path::PathBuf;

/// Most robots one run may have (the generator and the simulator hold the whole fleet).
const MAX_ROBOTS: u32 = 20_000;

/// Arguments of `baton experiment scale`.
#[derive(Debug, Args)]
pub struct ScaleArgs {
    /// Fleet sizes, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "N,N,…", default_value = "80,160,320,640,1000",
          value_parser = clap::value_parser!(u32).range(1..=MAX_ROBOTS as i64))]
    robots: Vec<u32>,
    /// Items (requests) per robot.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    items_per_robot: u32,
    /// Which maps: `density` (the grid's side grown with the square root of the fleet, 30 at 80
    /// robots), `fixed` (the paper's 30×30), or both.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "density,fixed"
    )]
    maps: Vec<MapArg>,
    /// Scenario seeds, comma-separated (seed 1 is `baton generate grid --seed 1`).
    #[arg(long, value_delimiter = ',', default_value = "1")]
    seeds: Vec<u64>,
    /// How often every robot reports, in the scenario's time unit (at 1000 robots every unit
    /// would exceed the simulator's report bound).
    #[arg(long, value_name = "T", default_value_t = 2.0)]
    report_interval: f64,
    /// Directory for the results (created if missing).
    #[arg(long, short, default_value = "out/scale")]
    out: PathBuf,
}

/// `--maps`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum MapArg {
    /// Constant density.
    Density,
    /// The fixed 30×30 grid.
    Fixed,
}

impl From<MapArg> for ScaleMap {
    fn from(m: MapArg) -> Self {
        match m {
            MapArg::Density => ScaleMap::Density,
            MapArg::Fixed => ScaleMap::Fixed,
        }
    }
}

/// The experiment the arguments ask for.
fn experiment_of(args: &ScaleArgs) -> anyhow::Result<Scale> {
    if !(args.report_interval.is_finite() && args.report_interval > 0.0) {
        bail!(
            "--report-interval must be a finite time > 0, got {}",
            args.report_interval
        );
    }
    let mut exp = Scale {
        fleets: args.robots.iter().map(|&n| n as usize).collect(),
        items_per_robot: args.items_per_robot as usize,
        maps: Vec::new(),
        seeds: Vec::new(),
        ..Scale::default()
    };
    for m in &args.maps {
        let m = ScaleMap::from(*m);
        if !exp.maps.contains(&m) {
            exp.maps.push(m);
        }
    }
    for &s in &args.seeds {
        if !exp.seeds.contains(&s) {
            exp.seeds.push(s);
        }
    }
    for (i, n) in exp.fleets.iter().enumerate() {
        if exp.fleets[..i].contains(n) {
            bail!("--robots lists {n} twice");
        }
    }
    exp.sim.report_interval = Time(args.report_interval);
    Ok(exp)
}

/// One finished run, for the progress lines on stderr.
fn progress(r: &ScaleResult) {
    let l = &r.latencies_us;
    eprintln!(
        "  {} {} robots × {} items on {}×{}, seed {}, transfers {}: mean {}, p99 {}{}",
        r.spec.map.name(),
        r.spec.robots,
        r.spec.items,
        r.spec.side,
        r.spec.side,
        r.spec.seed,
        if r.spec.transfers { "on" } else { "off" },
        latency_text(baton_sim::experiment::mean(l)),
        latency_text(baton_sim::experiment::percentile(l, 0.99)),
        if r.valid && !r.timed_out {
            ""
        } else {
            " (INVALID)"
        },
    );
}

/// Runs `baton experiment scale`.
pub fn run(args: ScaleArgs) -> Outcome {
    let exp = experiment_of(&args)?;
    std::fs::create_dir_all(&args.out).with_context(|| {
        format!(
            "cannot create the output directory `{}`",
            args.out.display()
        )
    })?;
    eprintln!(
        "scale: {} runs (fleets {:?}, {} items per robot, {} map(s), {} seed(s), with/without \
         transfers), one at a time",
        exp.runs().len(),
        exp.fleets,
        exp.items_per_robot,
        exp.maps.len(),
        exp.seeds.len()
    );
    let runs = run_scale(&exp, &progress)?;
    let points = summarize_scale(&runs);
    let table = scale_table(&points);
    let bad = runs.iter().filter(|r| !r.valid || r.timed_out).count();
    let verdict = if bad == 0 {
        "every history valid".to_string()
    } else {
        format!("{bad} runs invalid or timed out")
    };
    let header = format!(
        "Latency per request, {} items per robot, robots reporting every {}; {verdict}.\n",
        exp.items_per_robot, exp.sim.report_interval.0
    );
    let write = |name: &str, text: &str| {
        let path = args.out.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write `{}`", path.display()))
    };
    write("scale.csv", &scale_csv(&runs))?;
    write("scale.md", &format!("# Scale\n\n{header}\n{table}"))?;
    print!("{header}\n{table}");
    let mut names = vec!["scale.csv".to_string(), "scale.md".to_string()];
    names.push(file_name(&draw_scale_svg(&points, &args.out)?));
    let png = draw_scale_png(&points, &args.out);
    if let Ok(p) = &png {
        names.push(file_name(p));
    }
    eprintln!("wrote {} into {}", names.join(", "), args.out.display());
    png?;
    Ok(crate::exit_code(bad == 0))
}

fn file_name(p: &std::path::Path) -> String {
    p.file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}
