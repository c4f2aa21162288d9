//! `baton generate building`: an office tower from `baton_sim::building` (floors of rooms along
//! a corridor, lift lobbies, a mail room per floor, lifts), kept apart from `generate.rs` so the
//! grid generator's options can grow on their own.

use crate::files::write_output;
use crate::Outcome;
use anyhow::{bail, Context};
use baton::format::write_scenario;
use baton::model::WindowKind;
use baton_sim::building::{office_tower, Tower, TowerSpec};
use clap::Args;
use serde_json::Value;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `baton generate building`.
#[derive(Debug, Args)]
pub struct BuildingArgs {
    /// Floors (each a level and a zone `F1`, `F2`, …).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=200))]
    floors: u32,
    /// Robots; robot i lives on floor i mod F.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    robots: u32,
    /// Items (requests).
    #[arg(long)]
    items: usize,
    /// How many robots ride lifts (default: all). The others get `"zone": "Fk"`, their floor,
    /// and the planner keeps them on it (cross-floor items go through hand-overs).
    #[arg(long)]
    lift_robots: Option<u32>,
    /// Rooms on each side of a floor's corridor.
    #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u32).range(1..=1000))]
    rooms: u32,
    /// Lifts: 1 (at the west lobby) or 2 (one at each end).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=2))]
    lifts: u32,
    /// Hard time windows instead of soft ones (late items are rejected).
    #[arg(long)]
    hard: bool,
    /// Random seed: the same seed gives the same scenario.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where to write the scenario (default: standard output).
    #[arg(long, short)]
    out: Option<PathBuf>,
}

/// Runs `baton generate building`.
pub fn run(a: BuildingArgs) -> Outcome {
    let mut spec = TowerSpec::new(a.floors as usize, a.robots as usize, a.items);
    spec.rooms_per_side = a.rooms as usize;
    spec.lifts = a.lifts as usize;
    if let Some(k) = a.lift_robots {
        if k > a.robots {
            bail!("--lift-robots is {k}, more than the {} robots", a.robots);
        }
        spec.lift_robots = k as usize;
    }
    if a.hard {
        spec.windows = WindowKind::Hard;
    }
    let tower = office_tower(&spec, a.seed);
    let text = with_zones(&tower).context("writing the robots' zones")?;
    write_output(a.out.as_deref(), &text, "scenario")?;
    Ok(ExitCode::SUCCESS)
}

/// The scenario's JSON with `"zone"` on every floor-bound robot.
fn with_zones(t: &Tower) -> anyhow::Result<String> {
    let mut doc: Value = serde_json::from_str(&write_scenario(&t.scenario))?;
    let robots = doc["robots"].as_array_mut().context("no robots array")?;
    for (r, zone) in robots.iter_mut().zip(&t.zones) {
        if let (Some(o), Some(z)) = (r.as_object_mut(), zone) {
            o.insert("zone".into(), Value::String(z.clone()));
        }
    }
    Ok(serde_json::to_string_pretty(&doc)?)
}
