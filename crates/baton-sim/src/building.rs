//! An office tower: floors of one corridor with rooms on both sides, a lift lobby at each end
//! of the corridor, a mail room by the west lobby, and lifts joining the floors
//! ([`office_tower`]). Metres and seconds.
//!
//! Floor `Fk` (k = 1 at the bottom) has corridor nodes `Fk-c0 … Fk-cN` 6 m apart (N = rooms a
//! side + 1), rooms
//! `Fk-nI` and `Fk-sI` 5 m north and south of each inner corridor node, lobbies `Fk-lobby-A`
//! (4 m west of the corridor) and `Fk-lobby-B` (4 m east), the mail room `Fk-mail` (4 m from
//! lobby A), and the lift stops `A-Fk` and `B-Fk` 3 m from their lobbies. Lift A serves every
//! floor; lift B, at the other end, too when [`TowerSpec::lifts`] is 2. Floors are drawn 25 m
//! apart (coordinates are for drawing; only edges make distances).
//!
//! The layout names the levels, the lifts, a zone per floor (its nodes but the lift stops: where
//! a floor-bound robot may drive), and the mail rooms as places. Hand-overs happen at the lobbies
//! and mail rooms (the transfer points); an item may wait in a mail room (the stations).

use baton::map::{GraphEdge, GraphMap, Layout, Level, Lift, Map, Place, PlaceKind, Zone, ZoneMap};
use baton::model::{Item, Params, Robot, Scenario, WindowKind};
use baton::units::{Dist, Time};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// The tower and its work; [`TowerSpec::new`] has the defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct TowerSpec {
    /// Floors (≥ 1).
    pub floors: usize,
    /// Rooms on each side of a floor's corridor (≥ 1).
    pub rooms_per_side: usize,
    /// Lifts: 1 (A only) or 2 (A and B).
    pub lifts: usize,
    /// Robots.
    pub robots: usize,
    /// Of them, how many ride lifts; the others are bound to their floor's zone.
    pub lift_robots: usize,
    /// Items.
    pub items: usize,
    /// Robot speed (m/s), also the lifts' reference speed.
    pub speed: f64,
    /// Seconds to call, board and leave a lift.
    pub boarding_time: f64,
    /// Seconds per floor.
    pub floor_time: f64,
    /// Window length (s).
    pub window: f64,
    /// How long before its window opens a request is known (s).
    pub notice: f64,
    /// Hard or soft windows.
    pub windows: WindowKind,
}

impl TowerSpec {
    /// `floors` floors of 6 rooms a side, two lifts (one for a single floor), robots of 1 m/s
    /// that all ride lifts, lifts of 20 s boarding and 5 s a floor, soft 10-minute windows
    /// known 5 minutes ahead.
    pub fn new(floors: usize, robots: usize, items: usize) -> Self {
        TowerSpec {
            floors,
            rooms_per_side: 6,
            lifts: 2,
            robots,
            lift_robots: robots,
            items,
            speed: 1.0,
            boarding_time: 20.0,
            floor_time: 5.0,
            window: 600.0,
            notice: 300.0,
            windows: WindowKind::Soft,
        }
    }
}

/// A generated tower: the scenario, and for each robot the zone it is bound to (`None`: it
/// rides lifts). The scenario's floor-bound robots carry their floor's zone (`Robot::zone`,
/// one [`ZoneMap`] per floor shared by its robots), bound exactly as reading the written file
/// binds it, so an in-process user plans with zoned robots; `zones` names them.
#[derive(Clone, Debug)]
pub struct Tower {
    /// The scenario.
    pub scenario: Scenario,
    /// Each robot's zone name, aligned with `scenario.robots`.
    pub zones: Vec<Option<String>>,
}

/// Node ids of one floor as they are built.
struct Floor {
    rooms: Vec<u32>,
    mail: u32,
    lobbies: Vec<u32>,
}

/// Nodes and edges being built.
#[derive(Default)]
struct Builder {
    nodes: Vec<(String, f64, f64)>,
    edges: Vec<GraphEdge>,
}

impl Builder {
    fn node(&mut self, name: String, x: f64, y: f64) -> u32 {
        self.nodes.push((name, x, y));
        (self.nodes.len() - 1) as u32
    }
    /// An undirected corridor edge of the straight-line length.
    fn edge(&mut self, a: u32, b: u32) {
        let (pa, pb) = (&self.nodes[a as usize], &self.nodes[b as usize]);
        let length = (pb.1 - pa.1).hypot(pb.2 - pa.2);
        self.edges.push(GraphEdge {
            from: a,
            to: b,
            length,
            directed: false,
        });
    }
}

const LIFTS: [&str; 2] = ["A", "B"];

/// One floor `k` (0-based); returns its nodes and the lift stops it adds, lift by lift.
fn floor(b: &mut Builder, spec: &TowerSpec, k: usize, stops: &mut [Vec<u32>]) -> Floor {
    let f = format!("F{}", k + 1);
    let y0 = 25.0 * k as f64;
    let n = spec.rooms_per_side + 1;
    let corridor: Vec<u32> = (0..=n)
        .map(|i| b.node(format!("{f}-c{i}"), 6.0 * i as f64, y0))
        .collect();
    for w in corridor.windows(2) {
        b.edge(w[0], w[1]);
    }
    let mut rooms = Vec::new();
    for (i, &c) in corridor.iter().enumerate().take(n).skip(1) {
        for (side, dy) in [("n", 5.0), ("s", -5.0)] {
            let r = b.node(format!("{f}-{side}{i}"), 6.0 * i as f64, y0 + dy);
            b.edge(c, r);
            rooms.push(r);
        }
    }
    let ends = [(corridor[0], -4.0), (corridor[n], 6.0 * n as f64 + 4.0)];
    let mut lobbies = Vec::new();
    for (j, &(end, x)) in ends.iter().enumerate().take(spec.lifts.clamp(1, 2)) {
        let lobby = b.node(format!("{f}-lobby-{}", LIFTS[j]), x, y0);
        b.edge(end, lobby);
        lobbies.push(lobby);
        if spec.floors > 1 {
            let stop = b.node(format!("{}-{f}", LIFTS[j]), x, y0 + 3.0);
            b.edge(lobby, stop);
            stops[j].push(stop);
        }
    }
    let mail = b.node(format!("{f}-mail"), -4.0, y0 - 4.0);
    b.edge(lobbies[0], mail);
    Floor {
        rooms,
        mail,
        lobbies,
    }
}

/// The tower's map, its floors, and the transfer points (lobbies and mail rooms).
fn tower_map(spec: &TowerSpec) -> (GraphMap, Vec<Floor>) {
    let mut b = Builder::default();
    let mut stops = vec![Vec::new(); 2];
    let mut levels = Vec::new();
    let mut floors = Vec::new();
    for k in 0..spec.floors {
        let first = b.nodes.len() as u32;
        floors.push(floor(&mut b, spec, k, &mut stops));
        let nodes: Vec<u32> = (first..b.nodes.len() as u32).collect();
        levels.push(Level {
            name: format!("F{}", k + 1),
            nodes,
        });
    }
    let lifts: Vec<Lift> = stops
        .into_iter()
        .enumerate()
        .filter(|(_, s)| s.len() >= 2)
        .map(|(j, stops)| Lift {
            id: LIFTS[j].to_string(),
            stops,
            boarding_time: spec.boarding_time,
            floor_time: spec.floor_time,
            reference_speed: spec.speed,
        })
        .collect();
    let is_stop = |n: &u32| lifts.iter().any(|l| l.stops.contains(n));
    let zones = levels
        .iter()
        .map(|l| Zone {
            name: l.name.clone(),
            nodes: l.nodes.iter().copied().filter(|n| !is_stop(n)).collect(),
        })
        .collect();
    let places = floors
        .iter()
        .zip(&levels)
        .map(|(f, l)| Place {
            name: format!("{}-mail", l.name),
            node: f.mail,
            kind: PlaceKind::MailRoom,
        })
        .collect();
    let layout = Layout {
        levels,
        lifts,
        zones,
        places,
        doors: Vec::new(),
    };
    let mut edges = b.edges;
    edges.extend(layout.lift_edges(&layout.level_of(b.nodes.len())));
    (
        GraphMap::new(b.nodes, edges).with_layout(Arc::new(layout)),
        floors,
    )
}

/// The prices and service times of generated buildings (the tower, the building study's
/// office): 1 per metre and per second late, 10 s to pick up or deliver, 15 s a hand-over.
pub fn building_params(windows: WindowKind) -> Params {
    Params {
        windows,
        k_late: 1.0,
        retrieve_duration: Time(10.0),
        deliver_duration: Time(10.0),
        transfer_duration: Time(15.0),
        ..Params::default()
    }
}

/// A random tower scenario, the same for the same spec and seed. Robot `i` lives on floor
/// `i mod floors` (starting in a random room there, ending in its mail room); the first
/// `lift_robots` ride lifts, the others are bound to their floor. Half the items come from a
/// random floor's mail room, half from a random room; each goes to a random room anywhere.
pub fn office_tower(spec: &TowerSpec, seed: u64) -> Tower {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (map, floors) = tower_map(spec);
    let map: Arc<dyn Map> = Arc::new(map);
    let floor_zones = floor_zones(&map);
    let mut robots = Vec::with_capacity(spec.robots);
    let mut zones = Vec::with_capacity(spec.robots);
    for i in 0..spec.robots {
        let k = i % spec.floors.max(1);
        let f = &floors[k];
        let rides = i < spec.lift_robots;
        robots.push(Robot {
            id: format!("{}{i}", if rides { "lift-" } else { "floor-" }),
            start: f.rooms[rng.gen_range(0..f.rooms.len())],
            end: Some(f.mail),
            capacity: 2,
            speed: spec.speed,
            budget: Dist(20.0),
            available_from: Time::ZERO,
            end_latest: None,
            carrying: Vec::new(),
            zone: (!rides).then(|| floor_zones[k].clone()),
        });
        zones.push((!rides).then(|| format!("F{}", k + 1)));
    }
    let horizon = 20.0 * spec.items as f64;
    let room = |rng: &mut ChaCha8Rng| {
        let f = &floors[rng.gen_range(0..floors.len())];
        f.rooms[rng.gen_range(0..f.rooms.len())]
    };
    let items = (0..spec.items)
        .map(|i| {
            let pickup = if rng.gen_bool(0.5) {
                floors[rng.gen_range(0..floors.len())].mail
            } else {
                room(&mut rng)
            };
            let mut dropoff = room(&mut rng);
            while dropoff == pickup {
                dropoff = room(&mut rng);
            }
            let start = rng.gen_range(0.0..=horizon);
            Item {
                release: Time((start - spec.notice).max(0.0)),
                ..Item::new(
                    format!("m{i}"),
                    pickup,
                    dropoff,
                    Time(start),
                    Time(start + spec.window),
                )
            }
        })
        .collect();
    let mut transfer: Vec<u32> = floors
        .iter()
        .flat_map(|f| f.lobbies.iter().copied().chain([f.mail]))
        .collect();
    transfer.sort_unstable();
    let mut stations: Vec<u32> = floors.iter().map(|f| f.mail).collect();
    stations.sort_unstable();
    let scenario = Scenario {
        map,
        transfer_points: Some(transfer),
        stations,
        params: building_params(spec.windows),
        robots,
        items,
    };
    Tower { scenario, zones }
}

/// One shared [`ZoneMap`] per floor, named as the layout names it (`F1`, `F2`, …), in floor
/// order: what reading `"zone": "Fk"` from the file builds.
fn floor_zones(map: &Arc<dyn Map>) -> Vec<Arc<ZoneMap>> {
    let zones = map.layout().map(|l| l.zones.clone()).unwrap_or_default();
    zones
        .into_iter()
        .map(|z| Arc::new(ZoneMap::new(map.clone(), Some(z.name), z.nodes)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floors_are_joined_by_lifts_with_their_times() {
        let t = office_tower(&TowerSpec::new(3, 4, 0), 1);
        let m = &*t.scenario.map;
        let node = |n: &str| m.node(n).unwrap();
        // F1 mail → lobby A (4) → stop (3) → ride two floors 20 + 2·5 s at 1 m/s → lobby (3).
        assert_eq!(
            m.dist(node("F1-mail"), node("F3-lobby-A")).0,
            4.0 + 3.0 + 30.0 + 3.0
        );
        let l = m.layout().unwrap();
        assert_eq!(l.levels.len(), 3);
        assert_eq!(l.lifts.len(), 2);
        assert!(!l.zone("F2").unwrap().nodes.contains(&node("A-F2")));
        assert!(l.zone("F2").unwrap().nodes.contains(&node("F2-lobby-A")));
        // 8 corridor nodes, 12 rooms, 2 lobbies, 2 lift stops and 1 mail room per floor.
        assert_eq!(m.len(), 3 * 25);
    }

    #[test]
    fn lift_robots_are_the_first_k_and_the_rest_are_floor_bound() {
        let mut spec = TowerSpec::new(2, 4, 10);
        spec.lift_robots = 1;
        let t = office_tower(&spec, 7);
        assert_eq!(
            t.zones,
            [
                None,
                Some("F2".into()),
                Some("F1".into()),
                Some("F2".into())
            ]
        );
        assert_eq!(t.scenario.items.len(), 10);
        assert!(t.scenario.items.iter().all(|m| m.pickup != m.dropoff));
        let again = office_tower(&spec, 7);
        assert_eq!(again.scenario.items, t.scenario.items);
    }
}
