//! `baton generate`: scenarios from the generators of `baton-sim`.

use crate::files::write_output;
use crate::Outcome;
use baton::format::write_scenario;
use baton::model::{TransferChooser, WindowKind};
use baton_sim::generate::{paper_grid, GridSpec};
use baton_sim::lilim_gen::{generate, Class};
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
    /// A Li & Lim-style PDPTW instance of any size (their text format, for `baton import
    /// lilim` and `baton bench lilim`): customers, a route-first VRPTW solution, windows
    /// around its arrival times, and Li & Lim's pairing within routes. Prints the generating
    /// solution's vehicles and distance (a feasible reference) on stderr.
    Lilim(LilimArgs),
}

/// Arguments of `baton generate lilim`.
#[derive(Debug, Args)]
pub struct LilimArgs {
    /// Number of tasks (pickups plus deliveries; rounded up to even).
    #[arg(long, value_parser = clap::value_parser!(u32).range(2..=100_000))]
    tasks: u32,
    /// Li & Lim class: layout (r random, c clustered, rc mixed) and series (1 short, 2 long).
    #[arg(long, value_enum, default_value_t = LilimClass::Lr1)]
    class: LilimClass,
    /// Random seed: the same seed gives the same instance.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where to write the instance (default: standard output).
    #[arg(long, short)]
    out: Option<PathBuf>,
}

/// `--class` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum LilimClass {
    Lc1,
    Lc2,
    Lr1,
    Lr2,
    Lrc1,
    Lrc2,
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
    /// Blocks across and up (the paper's 30; grow it with the square root of the fleet to
    /// keep the density).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(6..=2000))]
    size: u32,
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
        Generate::Lilim(args) => lilim(args),
    }
}

fn lilim(args: LilimArgs) -> Outcome {
    let class = match args.class {
        LilimClass::Lc1 => Class::C1,
        LilimClass::Lc2 => Class::C2,
        LilimClass::Lr1 => Class::R1,
        LilimClass::Lr2 => Class::R2,
        LilimClass::Lrc1 => Class::RC1,
        LilimClass::Lrc2 => Class::RC2,
    };
    let g = generate(class, args.tasks as usize, args.seed);
    write_output(args.out.as_deref(), &g.text, "instance")?;
    eprintln!(
        "generating solution: {} vehicles, distance {:.2}",
        g.reference.vehicles, g.reference.distance
    );
    Ok(ExitCode::SUCCESS)
}

fn grid(args: GridArgs) -> Outcome {
    let mut spec = GridSpec::paper(args.items, args.robots as usize);
    spec.size = args.size;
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
