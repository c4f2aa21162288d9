//! Open-RMF navigation graphs in: the YAML that Open-RMF's building map tools write (`levels`
//! with `vertices` and `lanes`, `lifts`) as a `baton-scenario/1` graph map.
//!
//! What becomes what (docs/formats.md, Open-RMF):
//! - a vertex is a node, named by its `name`, or `v{index}` when that is empty, the index
//!   counting every vertex of the file in order (the waypoint index Open-RMF itself uses), so a
//!   node keeps its name whichever levels are imported; coordinates are kept (metres);
//! - a lane is an edge of straight-line length ([`lane_length`]); two opposite lanes make one
//!   undirected edge, a lane alone stays one-way; a lane's `door_name` joins the door of that
//!   name, which an operator can close by name ([`baton::map::door_edges`]);
//! - `pickup_dispenser`, `dropoff_ingestor` and `workcell_name` are named places, chargers and
//!   parking spots places of their kind (a robot's candidate home), holding points the transfer
//!   points (none: hand-overs anywhere), and a charger's `spawn_robot_name` a robot homed there;
//! - each level is a level of the map's layout and a zone of the same name (its nodes but the
//!   lift cabins), for robots bound to a floor; vertices with `lift: NAME` on several levels are
//!   that lift's stops, bottom to top in the file's level order, joined by rides that take
//!   [`RmfOptions::boarding_time`] plus [`RmfOptions::floor_time`] per floor.
//!
//! The YAML is read with `yaml-rust2` (`yaml.rs`): pure Rust, maintained, YAML 1.2, and its event
//! parser gives each node's line, so every problem names its line and its path.
//!
//! ```
//! let text = "levels:\n  L1:\n    vertices:\n    - [0, 0, {name: a}]\n    - [3, 4, {name: b}]\n    lanes:\n    - [0, 1, {}]\n    - [1, 0, {}]\n";
//! let sc = baton_sim::rmf::import(text, &baton_sim::rmf::RmfOptions::default()).unwrap();
//! let (a, b) = (sc.map.node("a").unwrap(), sc.map.node("b").unwrap());
//! assert_eq!(sc.map.dist(b, a).0, 5.0);
//! ```

mod walk;
pub mod yaml;

use crate::bench::{code, ImportError, Problems};
use baton::format::bounds::MIN_LENGTH;
use baton::format::{read_scenario, write_scenario};
use baton::map::{Door, GraphEdge, GraphMap, Layout, Level, Lift, Place, PlaceKind, Zone};
use baton::model::{Params, Robot, Scenario};
use baton::units::{Dist, Time};
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;
use walk::{Graph, Vertex};

/// The format's name in messages.
pub const FORMAT: &str = "Open-RMF navigation graph";

/// What the file does not say: which levels, the robots' speed, the lifts' times.
#[derive(Clone, Debug, PartialEq)]
pub struct RmfOptions {
    /// Import only this level (`None`: all levels).
    pub level: Option<String>,
    /// Speed of the robots homed at chargers (m/s), and the lifts' reference speed.
    pub speed: f64,
    /// Capacity of those robots.
    pub capacity: u32,
    /// Their transfer budget (metres).
    pub budget: f64,
    /// Seconds to call, board and leave a lift, once per ride.
    pub boarding_time: f64,
    /// Seconds a lift takes per floor.
    pub floor_time: f64,
}

impl Default for RmfOptions {
    /// 0.5 m/s robots of capacity 1 with a 5 m budget; lifts 20 s to board, 5 s a floor.
    fn default() -> Self {
        RmfOptions {
            level: None,
            speed: 0.5,
            capacity: 1,
            budget: 5.0,
            boarding_time: 20.0,
            floor_time: 5.0,
        }
    }
}

/// Reads a navigation graph as a scenario with no items (robots from `spawn_robot_name`).
///
/// # Errors
/// Every problem of the file, each with its line, a [`code`], the path and what to do.
pub fn import(text: &str, opts: &RmfOptions) -> Result<Scenario, ImportError> {
    let mut ps = Problems::new(FORMAT);
    let root = match yaml::parse(text) {
        Ok(Some(root)) => root,
        Ok(None) => {
            ps.push(
                0,
                code::BAD_HEADER,
                "the file is empty",
                "give a navigation graph with `levels`",
            );
            return Err(ps.into_error());
        }
        Err(e) => {
            let why = format!("not YAML: {} (column {})", e.message, e.column);
            ps.push(
                e.line,
                code::NOT_YAML,
                why,
                "fix the YAML syntax at that line",
            );
            return Err(ps.into_error());
        }
    };
    let g = walk::walk(&root, &mut ps);
    let chosen = chosen_levels(&g, opts, &mut ps);
    if ps.len() > 0 {
        return Err(ps.into_error());
    }
    let sc = assemble(&g, &chosen, opts, &mut ps);
    if ps.len() == 0 {
        recheck(&sc, &mut ps);
    }
    ps.finish(|| sc)
}

/// What the scenario reader says of the imported scenario (a robot id used twice, a home no
/// path leaves…), as problems of the file: what `baton import` writes must read back.
fn recheck(sc: &Scenario, ps: &mut Problems) {
    if let Err(e) = read_scenario(&write_scenario(sc)) {
        for f in e.errors {
            let why = format!("the imported scenario's {}: {}", f.path, f.reason);
            ps.push(0, code::UNSUPPORTED, why, f.hint);
        }
    }
}

/// [`import`] with [`RmfOptions::default`].
pub fn import_default(text: &str) -> Result<Scenario, ImportError> {
    import(text, &RmfOptions::default())
}

/// The building's name, when the file gives one.
pub fn building_name(text: &str) -> Option<String> {
    let root = yaml::parse(text).ok()??;
    root.get("building_name")?.text().map(str::to_string)
}

/// The indices of the levels to import.
fn chosen_levels(g: &Graph, opts: &RmfOptions, ps: &mut Problems) -> Vec<usize> {
    let Some(want) = &opts.level else {
        return (0..g.levels.len()).collect();
    };
    match g.levels.iter().position(|(n, _)| n == want) {
        Some(i) => vec![i],
        None => {
            let names: Vec<&str> = g.levels.iter().map(|(n, _)| n.as_str()).collect();
            let why = format!("levels: the file has no level \"{want}\"");
            ps.push(
                0,
                code::INVALID_VALUE,
                why,
                format!("choose one of: {}", names.join(", ")),
            );
            Vec::new()
        }
    }
}

/// A lane's length: the straight line between its vertices, and at least the shortest edge
/// the scenario format allows (`1e-6`), since two waypoints may share a spot (a lift cabin's
/// entry and its stop). Sound for planning: a shortest path is longer by at most `1e-6` per
/// such lane than the straight lines, far below any tolerance that matters in metres.
pub fn lane_length(a: (f64, f64), b: (f64, f64)) -> f64 {
    (b.0 - a.0).hypot(b.1 - a.1).max(MIN_LENGTH)
}

/// The imported vertices: the chosen levels' vertices in file order, with their node names.
struct Nodes<'a> {
    list: Vec<&'a Vertex>,
    /// Global vertex index → node id.
    id: HashMap<usize, u32>,
}

fn nodes<'a>(g: &'a Graph, chosen: &[usize], ps: &mut Problems) -> (Nodes<'a>, Vec<String>) {
    let list: Vec<&Vertex> = g
        .vertices
        .iter()
        .filter(|v| chosen.contains(&v.level))
        .collect();
    let mut names = Vec::with_capacity(list.len());
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut id = HashMap::new();
    for (i, v) in list.iter().enumerate() {
        let name = if v.name.is_empty() {
            format!("v{}", v.index)
        } else {
            v.name.clone()
        };
        if let Some(line) = seen.insert(name.clone(), v.line) {
            let why = format!("vertex name \"{name}\" is already used on line {line}");
            ps.push(
                v.line,
                code::DUPLICATE_ID,
                why,
                "give every vertex its own name (an empty name becomes v{index})",
            );
        }
        id.insert(v.index, i as u32);
        names.push(name);
    }
    (Nodes { list, id }, names)
}

fn assemble(g: &Graph, chosen: &[usize], opts: &RmfOptions, ps: &mut Problems) -> Scenario {
    let (nodes, names) = nodes(g, chosen, ps);
    let (mut edges, doors) = edges(g, &nodes);
    let lifts = lifts(g, chosen, &nodes, opts, ps);
    let levels: Vec<Level> = chosen
        .iter()
        .map(|&l| Level {
            name: g.levels[l].0.clone(),
            nodes: nodes
                .list
                .iter()
                .filter(|v| v.level == l)
                .map(|v| nodes.id[&v.index])
                .collect(),
        })
        .collect();
    let layout = Layout {
        zones: zones(&levels, &nodes),
        places: places(&nodes, &names),
        levels,
        lifts,
        doors,
    };
    edges.extend(layout.lift_edges(&layout.level_of(names.len())));
    let points = nodes
        .list
        .iter()
        .zip(&names)
        .map(|(v, n)| (n.clone(), v.x, v.y))
        .collect();
    let map = GraphMap::new(points, edges).with_layout(Arc::new(layout));
    let holding: Vec<u32> = nodes
        .list
        .iter()
        .filter(|v| v.holding)
        .map(|v| nodes.id[&v.index])
        .collect();
    Scenario {
        map: Arc::new(map),
        transfer_points: (!holding.is_empty()).then_some(holding),
        stations: Vec::new(),
        params: Params::default(),
        robots: robots(&nodes, opts),
        items: Vec::new(),
    }
}

/// Two vertices (smaller id first), which of the two directions have a lane, and the door.
type Pair<'a> = ((u32, u32), [bool; 2], Option<&'a str>);

/// Lanes paired into edges (two opposite lanes: one undirected edge), and the doors they pass.
fn edges(g: &Graph, nodes: &Nodes<'_>) -> (Vec<GraphEdge>, Vec<Door>) {
    // Each unordered pair once, in the order its first lane appears: (a→b seen, b→a seen, door).
    let mut pairs: Vec<Pair<'_>> = Vec::new();
    let mut at: HashMap<(u32, u32), usize> = HashMap::new();
    for l in &g.lanes {
        let (Some(&a), Some(&b)) = (nodes.id.get(&l.from), nodes.id.get(&l.to)) else {
            continue;
        };
        let key = (a.min(b), a.max(b));
        let i = *at.entry(key).or_insert_with(|| {
            pairs.push((key, [false; 2], None));
            pairs.len() - 1
        });
        pairs[i].1[usize::from(a > b)] = true;
        pairs[i].2 = pairs[i].2.or(l.door.as_deref());
    }
    let xy = |n: u32| (nodes.list[n as usize].x, nodes.list[n as usize].y);
    let mut doors: BTreeMap<&str, Vec<(u32, u32)>> = BTreeMap::new();
    let mut edges = Vec::with_capacity(pairs.len());
    for ((lo, hi), seen, door) in pairs {
        let (from, to) = if seen[0] { (lo, hi) } else { (hi, lo) };
        edges.push(GraphEdge {
            from,
            to,
            length: lane_length(xy(from), xy(to)),
            directed: !(seen[0] && seen[1]),
        });
        if let Some(d) = door {
            doors.entry(d).or_default().push((from, to));
        }
    }
    let doors = doors
        .into_iter()
        .map(|(name, edges)| Door {
            name: name.to_string(),
            edges,
        })
        .collect();
    (edges, doors)
}

/// Lifts with stops on two or more chosen levels (a lift seen on one level goes nowhere here).
fn lifts(
    g: &Graph,
    chosen: &[usize],
    nodes: &Nodes<'_>,
    opts: &RmfOptions,
    ps: &mut Problems,
) -> Vec<Lift> {
    let mut stops: BTreeMap<&str, Vec<(usize, u32)>> = BTreeMap::new();
    for v in &nodes.list {
        let Some(name) = v.lift.as_deref() else {
            continue;
        };
        if let Some(known) = &g.lifts {
            if !known.iter().any(|k| k == name) {
                let why = format!("vertex is in lift \"{name}\", which `lifts` does not list");
                ps.push(
                    v.line,
                    code::UNKNOWN_TASK,
                    why,
                    "add the lift to `lifts`, or correct the vertex's `lift`",
                );
                continue;
            }
        }
        let s = stops.entry(name).or_default();
        // The first vertex of a lift on a level is its stop there; others are joined by lanes.
        if !s.iter().any(|&(l, _)| l == v.level) {
            s.push((v.level, nodes.id[&v.index]));
        }
    }
    stops
        .into_iter()
        .filter(|(_, s)| s.len() >= 2 && chosen.len() >= 2)
        .map(|(id, mut s)| {
            s.sort_by_key(|&(l, _)| l);
            Lift {
                id: id.to_string(),
                stops: s.into_iter().map(|(_, n)| n).collect(),
                boarding_time: opts.boarding_time,
                floor_time: opts.floor_time,
                reference_speed: opts.speed,
            }
        })
        .collect()
}

/// One zone per level, named after it: its nodes but the lift cabins, where a floor-bound robot
/// may drive.
fn zones(levels: &[Level], nodes: &Nodes<'_>) -> Vec<Zone> {
    levels
        .iter()
        .filter_map(|l| {
            let mut ns: Vec<u32> = l
                .nodes
                .iter()
                .copied()
                .filter(|&n| nodes.list[n as usize].lift.is_none())
                .collect();
            ns.sort_unstable();
            (!ns.is_empty()).then(|| Zone {
                name: l.name.clone(),
                nodes: ns,
            })
        })
        .collect()
}

fn places(nodes: &Nodes<'_>, names: &[String]) -> Vec<Place> {
    let mut out = Vec::new();
    for (i, v) in nodes.list.iter().enumerate() {
        let node = i as u32;
        let mut add = |name: &str, kind| {
            out.push(Place {
                name: name.to_string(),
                node,
                kind,
            })
        };
        if let Some(d) = &v.dispenser {
            add(d, PlaceKind::Dispenser);
        }
        if let Some(d) = &v.ingestor {
            add(d, PlaceKind::Ingestor);
        }
        if let Some(w) = &v.workcell {
            add(w, PlaceKind::Workcell);
        }
        if v.charger {
            add(&names[i], PlaceKind::Charger);
        }
        if v.parking {
            add(&names[i], PlaceKind::Parking);
        }
    }
    out
}

/// A robot for each `spawn_robot_name`, starting and ending at its vertex (its charger).
fn robots(nodes: &Nodes<'_>, opts: &RmfOptions) -> Vec<Robot> {
    nodes
        .list
        .iter()
        .enumerate()
        .filter_map(|(i, v)| {
            Some(Robot {
                id: v.spawn.clone()?,
                start: i as u32,
                end: Some(i as u32),
                capacity: opts.capacity,
                speed: opts.speed,
                budget: Dist(opts.budget),
                available_from: Time::ZERO,
                end_latest: None,
                carrying: Vec::new(),
                zone: None,
            })
        })
        .collect()
}
