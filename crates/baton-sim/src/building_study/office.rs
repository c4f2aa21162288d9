//! The office site: an imported Open-RMF navigation graph (`baton import rmf-nav-graph`, e.g.
//! `bench/data/rmf/office_nav.yaml`) with a generated fleet and requests ([`office`]).
//!
//! The graph is cut into two **wings** at the median x coordinate ([`wings`]); every lane
//! that crosses the cut puts both its ends in both wings, so the wings share those nodes and a
//! west robot can hand an item to an east robot there. A bound robot keeps to its wing (an
//! explicit node-list zone); a free one drives the whole graph. Items go between the graph's
//! named places (dispensers, ingestors, parking spots, chargers; every node when it has none),
//! timed as the tower's are (a window of `window` seconds, known `notice` seconds ahead, opening
//! uniformly over 20 s per item).

use baton::map::{Map, NodeId, ZoneMap};
use baton::model::{Item, Robot, Scenario, WindowKind};
use baton::units::{Dist, Time};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// The office's fleet and work.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OfficeSpec {
    /// Robots (≥ 1).
    pub robots: usize,
    /// Of them, how many drive everywhere; the others keep to a wing, west and east in turn.
    pub free: usize,
    /// Items.
    pub items: usize,
    /// Hard or soft windows.
    pub windows: WindowKind,
}

/// Robot speed on the office graph (m/s), the importer's default.
pub const SPEED: f64 = 0.5;
/// Window length (s).
const WINDOW: f64 = 600.0;
/// How long before its window opens a request is known (s).
const NOTICE: f64 = 300.0;

/// The two wings, west then east, each sorted (see the module doc). A map with fewer than two
/// nodes, or no lanes, gives two copies of every node.
pub fn wings(map: &dyn Map) -> [Vec<NodeId>; 2] {
    let n = map.len() as NodeId;
    let mut xs: Vec<f64> = (0..n).map(|v| map.coords(v).0).collect();
    xs.sort_by(f64::total_cmp);
    let cut = match xs.len() {
        0 | 1 => return [(0..n).collect(), (0..n).collect()],
        k => (xs[k / 2 - 1] + xs[k / 2]) / 2.0,
    };
    let west = |v: NodeId| map.coords(v).0 < cut;
    let mut w: Vec<NodeId> = (0..n).filter(|&v| west(v)).collect();
    let mut e: Vec<NodeId> = (0..n).filter(|&v| !west(v)).collect();
    for edge in map.graph_edges().unwrap_or_default() {
        if west(edge.from) != west(edge.to) {
            w.extend([edge.from, edge.to]);
            e.extend([edge.from, edge.to]);
        }
    }
    for side in [&mut w, &mut e] {
        side.sort_unstable();
        side.dedup();
    }
    [w, e]
}

/// The nodes items go between: the layout's places, or every node.
fn places(map: &dyn Map) -> Vec<NodeId> {
    let mut v: Vec<NodeId> = map
        .layout()
        .map(|l| l.places.iter().map(|p| p.node).collect())
        .unwrap_or_default();
    v.sort_unstable();
    v.dedup();
    if v.len() < 2 {
        v = (0..map.len() as NodeId).collect();
    }
    v
}

/// A random office scenario on `base`'s map (its robots and items are replaced), the same for
/// the same spec and seed, and for every `free` and `windows` of the same seed but the fleet's
/// zones and the window kind. Robot `i` lives in wing `i mod 2`, starting and ending at a
/// random place of it.
pub fn office(base: &Scenario, spec: &OfficeSpec, seed: u64) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let map = base.map.clone();
    let [west, east] = wings(&*map);
    let zones = [
        Arc::new(ZoneMap::new(map.clone(), None, west)),
        Arc::new(ZoneMap::new(map.clone(), None, east)),
    ];
    let spots = places(&*map);
    let robots = (0..spec.robots)
        .map(|i| {
            let zone = &zones[i % 2];
            let mine: Vec<NodeId> = spots
                .iter()
                .copied()
                .filter(|&p| zone.contains(p))
                .collect();
            let home = match mine.len() {
                0 => zone.nodes()[0],
                k => mine[rng.gen_range(0..k)],
            };
            let free = i < spec.free;
            Robot {
                id: format!("{}{i}", if free { "free-" } else { "wing-" }),
                start: home,
                end: Some(home),
                capacity: 2,
                speed: SPEED,
                budget: Dist(10.0),
                available_from: Time::ZERO,
                end_latest: None,
                carrying: Vec::new(),
                zone: (!free).then(|| zone.clone()),
            }
        })
        .collect();
    let horizon = 20.0 * spec.items as f64;
    let items = (0..spec.items)
        .map(|i| {
            let pickup = spots[rng.gen_range(0..spots.len())];
            let mut dropoff = spots[rng.gen_range(0..spots.len())];
            while dropoff == pickup {
                dropoff = spots[rng.gen_range(0..spots.len())];
            }
            let start = rng.gen_range(0.0..=horizon);
            Item {
                release: Time((start - NOTICE).max(0.0)),
                ..Item::new(
                    format!("m{i}"),
                    pickup,
                    dropoff,
                    Time(start),
                    Time(start + WINDOW),
                )
            }
        })
        .collect();
    Scenario {
        map,
        transfer_points: base.transfer_points.clone(),
        stations: Vec::new(),
        params: crate::building::building_params(spec.windows),
        robots,
        items,
    }
}
