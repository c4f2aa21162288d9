//! `baton import`: public benchmark instances as `baton-scenario/1` files. The readers are
//! `baton_sim::lilim` and `baton_sim::pdpt`; this file reads the text, names the scenario after
//! the file and writes it.

use crate::files::write_output;
use crate::Outcome;
use anyhow::{anyhow, Context};
use baton::model::Scenario;
use baton_sim::bench::{scenario_json, ImportError};
use baton_sim::{lilim, pdpt};
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The instance formats.
#[derive(Debug, Subcommand)]
pub enum Import {
    /// A Li & Lim PDPTW instance (SINTEF format): Euclidean, K robots of capacity Q at the depot,
    /// hard pickup and delivery windows, service times; a fixed cost per robot used so that
    /// fewer vehicles rank first (docs/benchmarks.md).
    Lilim(ImportArgs),
    /// A PDPT instance with transfer stations (Lyu & Yu 2023, or Ghilas et al. 2018
    /// reformatted): Euclidean, hand-overs only at the stations, cost = distance.
    Pdpt(ImportArgs),
    /// An Open-RMF navigation graph (YAML): vertices as nodes (named, or `v{index}`), lanes as
    /// edges of straight-line length (opposite lanes: one undirected edge), doors by name,
    /// dispensers, ingestors, workcells, chargers and parking spots as named places, holding
    /// points as transfer points, levels joined by lifts, a robot per `spawn_robot_name`
    /// (docs/formats.md, Open-RMF).
    RmfNavGraph(crate::import_rmf::RmfArgs),
}

/// Arguments of `baton import lilim` and `baton import pdpt`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// The instance file.
    file: PathBuf,
    /// Where to write the scenario (default: standard output).
    #[arg(long, short)]
    out: Option<PathBuf>,
}

/// An instance reader: the file's text to a scenario, or every problem of the file.
pub type Reader = fn(&str) -> Result<Scenario, ImportError>;

/// Runs `baton import`.
pub fn run(i: Import) -> Outcome {
    let (args, what, read): (_, _, Reader) = match i {
        Import::Lilim(a) => (a, "Li & Lim PDPTW", lilim::import),
        Import::Pdpt(a) => (a, "PDPT", pdpt::import),
        Import::RmfNavGraph(a) => return crate::import_rmf::run(a),
    };
    let sc = load(&args.file, read)?;
    let name = format!(
        "{} ({what}, imported by baton import)",
        instance_name(&args.file)
    );
    write_output(args.out.as_deref(), &scenario_json(&sc, &name), "scenario")?;
    eprintln!(
        "imported {}: {} items, {} robots, {} nodes{}",
        args.file.display(),
        sc.items.len(),
        sc.robots.len(),
        sc.map.len(),
        sc.transfer_points
            .as_ref()
            .map_or(String::new(), |t| format!(", {} transfer points", t.len()))
    );
    Ok(ExitCode::SUCCESS)
}

/// The file name without its extension (`lc101`).
pub fn instance_name(path: &Path) -> String {
    path.file_stem().map_or_else(
        || path.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// Reads and imports one instance file; every problem of the file is in the error.
pub fn load(path: &Path, read: Reader) -> anyhow::Result<Scenario> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the instance file `{}`", path.display()))?;
    read(&text).map_err(|e| anyhow!("`{}` is {e}", path.display()))
}
