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
    let text = file_text(&tower).context("writing the scenario")?;
    write_output(a.out.as_deref(), &text, "scenario")?;
    Ok(ExitCode::SUCCESS)
}

/// The scenario's JSON, the floor-bound robots' `"zone"` included (the scenario carries it),
/// with every object's keys in alphabetical order: the form this command has always written
/// (it used to add the zones through a `serde_json::Value`, which sorts keys), kept so files
/// generated before and after compare byte for byte.
fn file_text(t: &Tower) -> anyhow::Result<String> {
    let doc: Value = serde_json::from_str(&write_scenario(&t.scenario))?;
    Ok(serde_json::to_string_pretty(&doc)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use baton::format::read_scenario;

    /// The text the command wrote before the scenario carried its zones: the zones added to
    /// the unzoned scenario's JSON.
    fn old_text(t: &Tower) -> String {
        let mut bare = t.scenario.clone();
        bare.robots.iter_mut().for_each(|r| r.zone = None);
        let mut doc: Value = serde_json::from_str(&write_scenario(&bare)).unwrap();
        let robots = doc["robots"].as_array_mut().unwrap();
        for (r, zone) in robots.iter_mut().zip(&t.zones) {
            if let (Some(o), Some(z)) = (r.as_object_mut(), zone) {
                o.insert("zone".into(), Value::String(z.clone()));
            }
        }
        serde_json::to_string_pretty(&doc).unwrap()
    }

    #[test]
    fn the_file_is_unchanged_and_reads_back_the_scenarios_zones() {
        let mut spec = TowerSpec::new(3, 6, 12);
        spec.lift_robots = 2;
        let t = office_tower(&spec, 5);
        let text = file_text(&t).unwrap();
        assert_eq!(text, old_text(&t));
        let read = read_scenario(&text).unwrap();
        for (r, (got, zone)) in t
            .scenario
            .robots
            .iter()
            .zip(read.robots.iter().zip(&t.zones))
        {
            assert_eq!(r.zone, got.zone, "robot {}", r.id);
            let name = r
                .zone
                .as_ref()
                .and_then(|z| z.zone_name().map(str::to_string));
            assert_eq!(&name, zone);
        }
        assert_eq!(
            t.scenario
                .robots
                .iter()
                .filter(|r| r.zone.is_some())
                .count(),
            4
        );
    }
}
