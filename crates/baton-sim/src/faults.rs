//! Fault specifications for the simulator: random delays, deaths, cancellations, blocked edges.
//!
//! A spec is JSON (inline or a file), with every part optional:
//! ```json
//! { "delay": { "probability": 0.1, "min": 1, "max": 5 },
//!   "deaths": [ { "robot": "r3", "at": 40 } ],
//!   "cancellations": [ { "item": "m5", "at": 30 } ],
//!   "blocks": [ { "from": "3,4", "to": "4,4", "at": 50, "reopen_at": 90 } ],
//!   "doors": [ { "door": "hardware_door", "at": 20 } ] }
//! ```
//! `doors` closes a door of the map's layout by name (every edge through it), as `blocks` would.
//! `delay`: each edge a robot starts to drive takes, with that probability, an extra time drawn
//! uniformly from `[min, max]`; an optional `"robots": ["r0"]` limits it to those robots.

use baton::map::NodeId;
use baton::model::Scenario;
use baton::units::Time;
use serde::Deserialize;

/// Random delays on edges.
#[derive(Clone, Debug, PartialEq)]
pub struct Delay {
    /// Chance per edge driven.
    pub probability: f64,
    /// Least extra time.
    pub min: Time,
    /// Most extra time.
    pub max: Time,
    /// Only these robots are delayed (`None`: all).
    pub robots: Option<Vec<usize>>,
}

/// An edge closed at a time and maybe reopened later.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block {
    /// One end.
    pub from: NodeId,
    /// The other end.
    pub to: NodeId,
    /// When it closes.
    pub at: Time,
    /// When it opens again.
    pub reopen_at: Option<Time>,
}

/// Everything that goes wrong in one simulated run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaultSpec {
    /// Random delays.
    pub delay: Option<Delay>,
    /// Robot index and time of death.
    pub deaths: Vec<(usize, Time)>,
    /// Item index and time of cancellation.
    pub cancellations: Vec<(usize, Time)>,
    /// Blocked edges.
    pub blocks: Vec<Block>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DelayWire {
    probability: f64,
    min: f64,
    max: f64,
    #[serde(default)]
    robots: Option<Vec<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DeathWire {
    robot: String,
    at: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CancelWire {
    item: String,
    at: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BlockWire {
    from: String,
    to: String,
    at: f64,
    #[serde(default)]
    reopen_at: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DoorWire {
    door: String,
    at: f64,
    #[serde(default)]
    reopen_at: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecWire {
    #[serde(default)]
    delay: Option<DelayWire>,
    #[serde(default)]
    deaths: Vec<DeathWire>,
    #[serde(default)]
    cancellations: Vec<CancelWire>,
    #[serde(default)]
    blocks: Vec<BlockWire>,
    #[serde(default)]
    doors: Vec<DoorWire>,
}

/// A fault spec that does not fit its scenario.
#[derive(Debug, thiserror::Error)]
#[error("fault spec: {0}")]
pub struct FaultError(pub String);

fn time(field: String, v: f64) -> Result<Time, FaultError> {
    if v.is_finite() && v >= 0.0 {
        Ok(Time(v))
    } else {
        Err(FaultError(format!(
            "{field}: must be a finite time ≥ 0, got {v}"
        )))
    }
}

/// `doors[i]`: a block for each edge of the door it names.
fn doors(i: usize, d: &DoorWire, sc: &Scenario, spec: &mut FaultSpec, errors: &mut Vec<String>) {
    let pairs = baton::map::door_edges(&*sc.map, &[d.door.as_str()]);
    let at = time(format!("doors[{i}].at"), d.at);
    let reopen = d
        .reopen_at
        .map(|t| time(format!("doors[{i}].reopen_at"), t))
        .transpose();
    match (pairs, at, reopen) {
        (Ok(pairs), Ok(at), Ok(reopen_at)) => {
            spec.blocks
                .extend(pairs.into_iter().map(|(from, to)| Block {
                    from,
                    to,
                    at,
                    reopen_at,
                }))
        }
        (Err(name), ..) => errors.push(format!("doors[{i}].door: the map has no door {name:?}")),
        (_, Err(e), _) | (_, _, Err(e)) => errors.push(e.0),
    }
}

/// Reads a fault spec (JSON text) against a scenario's robot, item and node ids; reports every
/// problem found.
pub fn parse_faults(json: &str, sc: &Scenario) -> Result<FaultSpec, FaultError> {
    let w: SpecWire =
        serde_json::from_str(json).map_err(|e| FaultError(format!("not a valid spec: {e}")))?;
    let mut errors = Vec::new();
    let mut spec = FaultSpec::default();
    if let Some(d) = w.delay {
        let ok = (0.0..=1.0).contains(&d.probability)
            && d.min >= 0.0
            && d.max >= d.min
            && d.max.is_finite();
        let robots = d.robots.as_ref().map(|ids| {
            ids.iter()
                .filter_map(|id| {
                    let r = sc.robot_index(id);
                    if r.is_none() {
                        errors.push(format!("delay.robots: no robot {id:?}"));
                    }
                    r
                })
                .collect()
        });
        if ok {
            spec.delay = Some(Delay {
                probability: d.probability,
                min: Time(d.min),
                max: Time(d.max),
                robots,
            });
        } else {
            errors.push("delay: need 0 ≤ probability ≤ 1 and 0 ≤ min ≤ max (finite)".to_string());
        }
    }
    for (i, d) in w.deaths.iter().enumerate() {
        match (
            sc.robot_index(&d.robot),
            time(format!("deaths[{i}].at"), d.at),
        ) {
            (Some(r), Ok(t)) => spec.deaths.push((r, t)),
            (None, _) => errors.push(format!("deaths[{i}].robot: no robot {:?}", d.robot)),
            (_, Err(e)) => errors.push(e.0),
        }
    }
    for (i, c) in w.cancellations.iter().enumerate() {
        match (
            sc.item_index(&c.item),
            time(format!("cancellations[{i}].at"), c.at),
        ) {
            (Some(m), Ok(t)) => spec.cancellations.push((m, t)),
            (None, _) => errors.push(format!("cancellations[{i}].item: no item {:?}", c.item)),
            (_, Err(e)) => errors.push(e.0),
        }
    }
    for (i, b) in w.blocks.iter().enumerate() {
        let from = sc.map.node(&b.from);
        let to = sc.map.node(&b.to);
        let at = time(format!("blocks[{i}].at"), b.at);
        let reopen = b
            .reopen_at
            .map(|t| time(format!("blocks[{i}].reopen_at"), t))
            .transpose();
        match (from, to, at, reopen) {
            (Some(from), Some(to), Ok(at), Ok(reopen_at)) => spec.blocks.push(Block {
                from,
                to,
                at,
                reopen_at,
            }),
            (None, ..) => errors.push(format!("blocks[{i}].from: no node {:?}", b.from)),
            (_, None, ..) => errors.push(format!("blocks[{i}].to: no node {:?}", b.to)),
            (_, _, Err(e), _) | (_, _, _, Err(e)) => errors.push(e.0),
        }
    }
    for (i, d) in w.doors.iter().enumerate() {
        doors(i, d, sc, &mut spec, &mut errors);
    }
    if errors.is_empty() {
        Ok(spec)
    } else {
        Err(FaultError(errors.join("; ")))
    }
}
