//! `baton import rmf-nav-graph`: an Open-RMF navigation graph (YAML) as a `baton-scenario/1`
//! graph map; the reader is `baton_sim::rmf`. `baton serve --map` reads the same files
//! ([`load_rmf`]).

use crate::files::write_output;
use crate::import::instance_name;
use crate::Outcome;
use anyhow::{anyhow, bail, Context};
use baton::model::Scenario;
use baton_sim::bench::scenario_json;
use baton_sim::rmf::{self, RmfOptions};
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `baton import rmf-nav-graph`.
#[derive(Debug, Args)]
pub struct RmfArgs {
    /// The navigation graph (`.yaml`, as Open-RMF's building map tools write it).
    file: PathBuf,
    /// Import only this level.
    #[arg(long, conflicts_with = "all_levels")]
    level: Option<String>,
    /// Import every level, joined by the lifts (the default).
    #[arg(long)]
    all_levels: bool,
    /// Speed of the robots homed at chargers (`spawn_robot_name`), in m/s; also the lifts'
    /// reference speed (a ride's length is its time at this speed).
    #[arg(long, default_value_t = 0.5)]
    speed: f64,
    /// Seconds to call, board and leave a lift (once per ride).
    #[arg(long, default_value_t = 20.0)]
    lift_boarding: f64,
    /// Seconds a lift takes per floor.
    #[arg(long, default_value_t = 5.0)]
    lift_floor_time: f64,
    /// Where to write the scenario (default: standard output).
    #[arg(long, short)]
    out: Option<PathBuf>,
}

impl RmfArgs {
    fn options(&self) -> anyhow::Result<RmfOptions> {
        let positive = |x: f64, name: &str| {
            if x.is_finite() && x > 0.0 {
                Ok(x)
            } else {
                Err(anyhow!("{name} must be a number > 0, not {x}"))
            }
        };
        if !(self.lift_floor_time.is_finite() && self.lift_floor_time >= 0.0) {
            bail!("--lift-floor-time must be a number ≥ 0");
        }
        Ok(RmfOptions {
            level: self.level.clone(),
            speed: positive(self.speed, "--speed")?,
            boarding_time: positive(self.lift_boarding, "--lift-boarding")?,
            floor_time: self.lift_floor_time,
            ..RmfOptions::default()
        })
    }
}

/// Runs `baton import rmf-nav-graph`.
pub fn run(a: RmfArgs) -> Outcome {
    let opts = a.options()?;
    let (sc, text) = load_rmf(&a.file, &opts)?;
    let building = rmf::building_name(&text).unwrap_or_else(|| instance_name(&a.file));
    let name = format!("{building} (Open-RMF navigation graph, imported by baton import)");
    write_output(a.out.as_deref(), &scenario_json(&sc, &name), "scenario")?;
    let layout = sc.map.layout();
    let count = |f: fn(&baton::map::Layout) -> usize| layout.map_or(0, |l| f(l));
    eprintln!(
        "imported {}: {} nodes, {} edges, {} levels, {} lifts, {} doors, {} places, {} robots",
        a.file.display(),
        sc.map.len(),
        sc.map.graph_edges().map_or(0, <[_]>::len),
        count(|l| l.levels.len()),
        count(|l| l.lifts.len()),
        count(|l| l.doors.len()),
        count(|l| l.places.len()),
        sc.robots.len(),
    );
    Ok(ExitCode::SUCCESS)
}

/// Reads and imports a navigation graph; every problem of the file is in the error.
pub fn load_rmf(path: &Path, opts: &RmfOptions) -> anyhow::Result<(Scenario, String)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the navigation graph `{}`", path.display()))?;
    let sc = rmf::import(&text, opts).map_err(|e| anyhow!("`{}` is {e}", path.display()))?;
    Ok((sc, text))
}

/// True when `path` names a YAML file (how `baton serve --map` tells a navigation graph from
/// a `baton-scenario/1` map).
pub fn is_yaml(path: &Path) -> bool {
    matches!(
        path.extension().and_then(|e| e.to_str()),
        Some("yaml" | "yml" | "YAML" | "YML")
    )
}
