//! `baton generate`: scenarios from the generators of `baton-sim`.

use crate::files::write_output;
use crate::Outcome;
use baton::format::write_scenario;
use baton::model::{TransferChooser, WindowKind};
use baton_sim::generate::{paper_grid, GridSpec};
use clap::{Args, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

/// The generators (room for an office building and others next to `grid`).
#[derive(Debug, Subcommand)]
pub enum Generate {
    /// The paper's experiment (Section VI-B): a 30×30-block grid, robots with stations,
    /// capacity 3, budget 5 blocks, soft 10-minute windows, K_late = 50.
    Grid(GridArgs),
    /// An office tower: floors of rooms along a corridor, lift lobbies at both ends, a mail room
    /// per floor, lifts joining the floors (20 s to board, 5 s a floor); metres and seconds,
    /// robots of 1 m/s, soft 10-minute windows (docs/formats.md, Buildings).
    Building(crate::generate_building::BuildingArgs),
}

/// Arguments of `baton generate grid`.
#[derive(Debug, Args)]
pub struct GridArgs {
    /// Number of items (requests).
    #[arg(long)]
    items: usize,
    /// Number of robots.
    #[arg(long, default_value_t = 80, value_parser = clap::value_parser!(u32).range(1..))]
    robots: u32,
    /// Random seed: the same seed gives the same scenario.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where to write the scenario (default: standard output).
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Hard time windows instead of the paper's soft ones (late items are rejected).
    #[arg(long)]
    hard: bool,
    /// Transfer-point chooser: the paper's first shared node, or the least-detour meeting node.
    #[arg(long, value_enum, default_value_t = Chooser::Paper)]
    chooser: Chooser,
    /// What the ten-minute window bounds: the paper says "a small time window of ten minutes
    /// for delivery", "informed of each request half an hour before the time window begins".
    #[arg(long, value_enum, default_value_t)]
    window: crate::window::Window,
}

/// `--chooser` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Chooser {
    /// The first node of one robot's leg that lies on a shortest path of the other's.
    Paper,
    /// Also the nodes of least combined detour, so robots passing close by can meet.
    Meeting,
}

/// Runs `baton generate`.
pub fn run(g: Generate) -> Outcome {
    match g {
        Generate::Grid(args) => grid(args),
        Generate::Building(args) => crate::generate_building::run(args),
    }
}

fn grid(args: GridArgs) -> Outcome {
    let mut spec = GridSpec::paper(args.items, args.robots as usize);
    if args.hard {
        spec.windows = WindowKind::Hard;
    }
    spec.chooser = match args.chooser {
        Chooser::Paper => TransferChooser::Paper,
        Chooser::Meeting => TransferChooser::Meeting,
    };
    spec.reading = args.window.into();
    let sc = paper_grid(&spec, args.seed);
    write_output(args.out.as_deref(), &write_scenario(&sc), "scenario")?;
    Ok(ExitCode::SUCCESS)
}
