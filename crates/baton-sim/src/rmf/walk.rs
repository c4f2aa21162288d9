//! Walking a parsed navigation graph into its vertices, lanes and lifts, every problem recorded
//! with its line and path (`levels.L1.lanes[3][1]`).

use super::yaml::Node;
use crate::bench::{code, Problems};

/// A vertex as the file gives it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Vertex {
    /// Index into [`Graph::levels`].
    pub level: usize,
    /// Its index over all levels in file order (the waypoint index Open-RMF gives it).
    pub index: usize,
    /// Its `name`, empty when it has none.
    pub name: String,
    pub x: f64,
    pub y: f64,
    pub line: usize,
    pub charger: bool,
    pub parking: bool,
    pub holding: bool,
    pub lift: Option<String>,
    pub dispenser: Option<String>,
    pub ingestor: Option<String>,
    pub workcell: Option<String>,
    pub spawn: Option<String>,
}

/// A lane: one direction between two vertices (global indices).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Lane {
    pub from: usize,
    pub to: usize,
    pub door: Option<String>,
}

/// What the file holds.
#[derive(Debug, Default)]
pub(super) struct Graph {
    pub building: Option<String>,
    /// Level names in file order, with the line of each.
    pub levels: Vec<(String, usize)>,
    pub vertices: Vec<Vertex>,
    pub lanes: Vec<Lane>,
    /// The names of `lifts` when the file has that key (`None`: it has none, as older files).
    pub lifts: Option<Vec<String>>,
}

/// The graph in `root`; problems go to `ps` (the graph is then incomplete).
pub(super) fn walk(root: &Node, ps: &mut Problems) -> Graph {
    let mut g = Graph::default();
    if root.entries().is_none() {
        let why = format!(
            "(file): the file must be a mapping with `levels`, found {}",
            root.describe()
        );
        ps.push(
            root.line,
            code::WRONG_TYPE,
            why,
            "see Open-RMF's navigation graph format (docs/formats.md, Open-RMF)",
        );
        return g;
    }
    g.building = root
        .get("building_name")
        .and_then(Node::text)
        .map(str::to_string);
    g.lifts = root.get("lifts").map(|l| lift_names(l, ps));
    let Some(levels) = root.get("levels") else {
        ps.push(
            root.line,
            code::MISSING_FIELD,
            "levels: the file has no `levels`",
            "add `levels:` with one entry per level",
        );
        return g;
    };
    let Some(entries) = levels.entries() else {
        let why = format!(
            "levels: must be a mapping from level names to levels, found {}",
            levels.describe()
        );
        ps.push(
            levels.line,
            code::WRONG_TYPE,
            why,
            "write `levels:` then `  L1:` and the level's vertices and lanes",
        );
        return g;
    };
    if entries.is_empty() {
        ps.push(
            levels.line,
            code::INVALID_VALUE,
            "levels: the file has no level",
            "add at least one level",
        );
    }
    for (name, level) in entries {
        let path = format!("levels.{name}");
        let i = g.levels.len();
        g.levels.push((name.clone(), level.line));
        walk_level(&mut g, i, level, &path, ps);
    }
    g
}

fn lift_names(lifts: &Node, ps: &mut Problems) -> Vec<String> {
    if lifts.is_null() {
        return Vec::new();
    }
    match lifts.entries() {
        Some(e) => e.iter().map(|(k, _)| k.clone()).collect(),
        None => {
            let why = format!(
                "lifts: must be a mapping from lift names to their properties, found {}",
                lifts.describe()
            );
            ps.push(
                lifts.line,
                code::WRONG_TYPE,
                why,
                "write `lifts:` then `  LIFT_A: {position: [x, y, yaw], dims: [w, d]}`",
            );
            Vec::new()
        }
    }
}

fn walk_level(g: &mut Graph, level: usize, node: &Node, path: &str, ps: &mut Problems) {
    if node.entries().is_none() {
        let why = format!(
            "{path}: a level must be a mapping with `vertices` and `lanes`, found {}",
            node.describe()
        );
        ps.push(
            node.line,
            code::WRONG_TYPE,
            why,
            "write the level's `vertices:` and `lanes:` under its name",
        );
        return;
    }
    let first = g.vertices.len();
    match node.get("vertices").filter(|v| !v.is_null()) {
        None => {
            let why = format!("{path}.vertices: the level has no `vertices`");
            ps.push(
                node.line,
                code::MISSING_FIELD,
                why,
                "add `vertices:` with one `[x, y, {name: …}]` per waypoint",
            );
        }
        Some(vs) => match vs.items() {
            Some(items) => {
                for (i, v) in items.iter().enumerate() {
                    let at = format!("{path}.vertices[{i}]");
                    if let Some(v) = vertex(v, level, first + i, &at, ps) {
                        g.vertices.push(v);
                    }
                }
            }
            None => seq_expected(vs, &format!("{path}.vertices"), ps),
        },
    }
    let count = node
        .get("vertices")
        .and_then(Node::items)
        .map_or(0, <[Node]>::len);
    if let Some(lanes) = node.get("lanes").filter(|l| !l.is_null()) {
        match lanes.items() {
            Some(items) => {
                for (i, l) in items.iter().enumerate() {
                    let at = format!("{path}.lanes[{i}]");
                    if let Some(l) = lane(l, first, count, &at, ps) {
                        g.lanes.push(l);
                    }
                }
            }
            None => seq_expected(lanes, &format!("{path}.lanes"), ps),
        }
    }
}

fn seq_expected(n: &Node, path: &str, ps: &mut Problems) {
    let why = format!("{path}: must be a sequence, found {}", n.describe());
    ps.push(
        n.line,
        code::WRONG_TYPE,
        why,
        "write one `- [...]` entry per element",
    );
}

/// `[x, y, {attributes}]`.
fn vertex(v: &Node, level: usize, index: usize, path: &str, ps: &mut Problems) -> Option<Vertex> {
    let Some(parts) = v.items().filter(|p| (2..=3).contains(&p.len())) else {
        let why = format!(
            "{path}: a vertex must be [x, y, {{attributes}}], found {}",
            v.describe()
        );
        ps.push(
            v.line,
            code::WRONG_TYPE,
            why,
            "write it as [x, y, {name: …}]",
        );
        return None;
    };
    let x = coordinate(&parts[0], &format!("{path}[0]"), ps);
    let y = coordinate(&parts[1], &format!("{path}[1]"), ps);
    let empty = Node {
        line: v.line,
        value: super::yaml::Value::Map(Vec::new()),
    };
    let attrs = parts.get(2).filter(|a| !a.is_null()).unwrap_or(&empty);
    let apath = format!("{path}[2]");
    if attrs.entries().is_none() {
        let why = format!(
            "{apath}: a vertex's attributes must be a mapping, found {}",
            attrs.describe()
        );
        ps.push(
            attrs.line,
            code::WRONG_TYPE,
            why,
            "write them as {name: …, is_charger: true}",
        );
        return None;
    }
    let text = |k: &str, ps: &mut Problems| text_attr(attrs, k, &apath, ps);
    let flag = |k: &str, ps: &mut Problems| flag_attr(attrs, k, &apath, ps);
    Some(Vertex {
        level,
        index,
        name: text("name", ps).unwrap_or_default(),
        line: v.line,
        charger: flag("is_charger", ps),
        parking: flag("is_parking_spot", ps),
        holding: flag("is_holding_point", ps),
        lift: text("lift", ps).filter(|s| !s.is_empty()),
        dispenser: text("pickup_dispenser", ps).filter(|s| !s.is_empty()),
        ingestor: text("dropoff_ingestor", ps).filter(|s| !s.is_empty()),
        workcell: text("workcell_name", ps).filter(|s| !s.is_empty()),
        spawn: text("spawn_robot_name", ps).filter(|s| !s.is_empty()),
        x: x?,
        y: y?,
    })
}

/// A coordinate within Baton's bound (docs/formats.md, Bounds).
fn coordinate(n: &Node, path: &str, ps: &mut Problems) -> Option<f64> {
    const LIMIT: f64 = baton::format::bounds::MAX_COORD;
    match n.number() {
        Some(x) if x.abs() <= LIMIT => Some(x),
        Some(x) => {
            let why = format!("{path}: {x} is beyond the coordinate bound of ±{LIMIT:e}");
            ps.push(
                n.line,
                code::INVALID_VALUE,
                why,
                "use coordinates in metres within ±1e9",
            );
            None
        }
        None => {
            let why = format!(
                "{path}: a coordinate must be a number, found {}",
                n.describe()
            );
            ps.push(
                n.line,
                code::NOT_A_NUMBER,
                why,
                "write the coordinate in metres, such as 12.5",
            );
            None
        }
    }
}

fn text_attr(attrs: &Node, k: &str, path: &str, ps: &mut Problems) -> Option<String> {
    let v = attrs.get(k).filter(|v| !v.is_null())?;
    match (v.text(), v.items()) {
        (Some(t), _) => Some(t.to_string()),
        _ => {
            let why = format!("{path}.{k}: must be a text, found {}", v.describe());
            ps.push(
                v.line,
                code::WRONG_TYPE,
                why,
                format!("write `{k}: some_name`"),
            );
            None
        }
    }
}

fn flag_attr(attrs: &Node, k: &str, path: &str, ps: &mut Problems) -> bool {
    let Some(v) = attrs.get(k).filter(|v| !v.is_null()) else {
        return false;
    };
    v.boolean().unwrap_or_else(|| {
        let why = format!("{path}.{k}: must be true or false, found {}", v.describe());
        ps.push(
            v.line,
            code::WRONG_TYPE,
            why,
            format!("write `{k}: true` or `{k}: false`"),
        );
        false
    })
}

/// `[from, to, {attributes}]` with vertex indices of this level (`count` vertices from `first`).
fn lane(l: &Node, first: usize, count: usize, path: &str, ps: &mut Problems) -> Option<Lane> {
    let Some(parts) = l.items().filter(|p| (2..=3).contains(&p.len())) else {
        let why = format!(
            "{path}: a lane must be [from, to, {{attributes}}], found {}",
            l.describe()
        );
        ps.push(
            l.line,
            code::WRONG_TYPE,
            why,
            "write it as [0, 1, {}] with the indices of two vertices of this level",
        );
        return None;
    };
    let end = |i: usize, ps: &mut Problems| {
        let n = &parts[i];
        let at = format!("{path}[{i}]");
        let k = n.number().filter(|x| x.fract() == 0.0 && *x >= 0.0);
        match k {
            Some(k) if (k as usize) < count => Some(first + k as usize),
            Some(k) => {
                let why =
                    format!("{at}: vertex {k} does not exist: the level has {count} vertices");
                ps.push(
                    n.line,
                    code::UNKNOWN_TASK,
                    why,
                    format!("use an index from 0 to {}", count.saturating_sub(1)),
                );
                None
            }
            None => {
                let why = format!(
                    "{at}: a lane end must be a vertex index, found {}",
                    n.describe()
                );
                ps.push(
                    n.line,
                    code::NOT_A_NUMBER,
                    why,
                    "write the index of a vertex of this level, counting from 0",
                );
                None
            }
        }
    };
    let (from, to) = (end(0, ps), end(1, ps));
    let door = parts.get(2).filter(|a| !a.is_null()).and_then(|a| {
        if a.entries().is_none() {
            let why = format!(
                "{path}[2]: a lane's attributes must be a mapping, found {}",
                a.describe()
            );
            ps.push(
                a.line,
                code::WRONG_TYPE,
                why,
                "write them as {door_name: …} or {}",
            );
            return None;
        }
        text_attr(a, "door_name", &format!("{path}[2]"), ps).filter(|s| !s.is_empty())
    });
    let (from, to) = (from?, to?);
    if from == to {
        let why = format!(
            "{path}: the lane goes from vertex {} to itself",
            from - first
        );
        ps.push(
            l.line,
            code::INVALID_VALUE,
            why,
            "remove the lane, or give it two different vertices",
        );
        return None;
    }
    Some(Lane { from, to, door })
}
