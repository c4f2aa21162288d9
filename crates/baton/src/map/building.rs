//! A building's layout on a graph map: levels, lifts, doors, zones and named places.
//!
//! The planner only ever sees distances, so everything here is either turned into edges when the
//! map is built (a lift's rides, see [`Lift::ride_length`]) or kept as names for people and tools:
//! which level a node is on (for drawing and for floor-bound robots), which edges a door spans (so
//! an operator closes `hardware_door` by name), which nodes a zone covers (what `robots[].zone`
//! refers to), and what a node is for (a dispenser, a charger).
//!
//! **Time-based edges.** Travel time in Baton is distance / robot speed, and cost counts
//! distance. A lift is given in time (a boarding time per ride, a travel time per floor), so a
//! ride becomes an edge whose length is the distance the lift's `reference_speed` covers in that
//! time: a robot driving at exactly that speed spends exactly the lift's time in it, and the ride
//! costs what driving that long would. The generator and the importer set `reference_speed` to
//! the fleet's speed; a robot of another speed spends `reference_speed / speed` times the lift's
//! time, which is the price of keeping one distance per edge (see ARCHITECTURE.md, Maps).

use super::{GraphEdge, NodeId};
use std::collections::HashMap;

/// One level (floor) of a building and the nodes on it.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// The level's name (`L1`, `F3`).
    pub name: String,
    /// Its nodes, in the file's order; a node is on one level at most.
    pub nodes: Vec<NodeId>,
}

/// A lift: one stop node per level it serves, joined by rides.
#[derive(Clone, Debug, PartialEq)]
pub struct Lift {
    /// The lift's id.
    pub id: String,
    /// Its stops, one per served level, bottom to top (levels in [`Layout::levels`] order).
    pub stops: Vec<NodeId>,
    /// Time to call, board and leave the lift, paid once per ride (seconds, > 0).
    pub boarding_time: f64,
    /// Time to travel one floor (seconds, ≥ 0).
    pub floor_time: f64,
    /// The speed at which a ride's length takes exactly its time (distance units per second).
    pub reference_speed: f64,
}

impl Lift {
    /// The length of a ride over `floors` floors: `reference_speed · (boarding_time + floors ·
    /// floor_time)`. Why a length: see the module doc. Since every ride pays the boarding time
    /// once, riding straight through is shorter than stopping on the way, so the shortest path
    /// between two stops is the direct ride and the map stays metric.
    pub fn ride_length(&self, floors: usize) -> f64 {
        self.reference_speed * (self.boarding_time + floors as f64 * self.floor_time)
    }
}

/// A door: the undirected connections it closes.
#[derive(Clone, Debug, PartialEq)]
pub struct Door {
    /// The door's name (`hardware_door`).
    pub name: String,
    /// Node pairs of the edges through it.
    pub edges: Vec<(NodeId, NodeId)>,
}

/// A named set of nodes a robot may be bound to (a floor, a wing).
#[derive(Clone, Debug, PartialEq)]
pub struct Zone {
    /// The zone's name, what `robots[].zone` refers to.
    pub name: String,
    /// Its nodes, sorted and without repeats.
    pub nodes: Vec<NodeId>,
}

/// What a named place is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlaceKind {
    /// Hands items out (Open-RMF `pickup_dispenser`).
    Dispenser,
    /// Takes items in (Open-RMF `dropoff_ingestor`).
    Ingestor,
    /// A workcell (Open-RMF `workcell_name`).
    Workcell,
    /// A charger, a robot's candidate home.
    Charger,
    /// A parking spot, a robot's candidate home.
    Parking,
    /// A mail room or a locker, where items may wait.
    MailRoom,
}

impl PlaceKind {
    /// Every kind, in the order files list them.
    pub const ALL: [PlaceKind; 6] = [
        PlaceKind::Dispenser,
        PlaceKind::Ingestor,
        PlaceKind::Workcell,
        PlaceKind::Charger,
        PlaceKind::Parking,
        PlaceKind::MailRoom,
    ];

    /// The word files use.
    pub fn word(self) -> &'static str {
        match self {
            PlaceKind::Dispenser => "dispenser",
            PlaceKind::Ingestor => "ingestor",
            PlaceKind::Workcell => "workcell",
            PlaceKind::Charger => "charger",
            PlaceKind::Parking => "parking",
            PlaceKind::MailRoom => "mail_room",
        }
    }

    /// The kind a word names.
    pub fn from_word(w: &str) -> Option<PlaceKind> {
        PlaceKind::ALL.into_iter().find(|k| k.word() == w)
    }
}

/// A node named for what it is for.
#[derive(Clone, Debug, PartialEq)]
pub struct Place {
    /// The place's name (`coke_dispenser`); may equal the node's own name.
    pub name: String,
    /// Where it is.
    pub node: NodeId,
    /// What it is for.
    pub kind: PlaceKind,
}

/// Everything a building knows beyond nodes and edges. Empty for a plain graph.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Layout {
    /// Levels, bottom to top.
    pub levels: Vec<Level>,
    /// Lifts; their rides are edges of the map ([`Layout::lift_edges`]).
    pub lifts: Vec<Lift>,
    /// Doors by name.
    pub doors: Vec<Door>,
    /// Zones by name.
    pub zones: Vec<Zone>,
    /// Named places.
    pub places: Vec<Place>,
}

impl Layout {
    /// True when there is nothing in it.
    pub fn is_empty(&self) -> bool {
        self.levels.is_empty()
            && self.lifts.is_empty()
            && self.doors.is_empty()
            && self.zones.is_empty()
            && self.places.is_empty()
    }

    /// The index of each node's level (`None`: on no level), for a map of `len` nodes.
    pub fn level_of(&self, len: usize) -> Vec<Option<usize>> {
        let mut out = vec![None; len];
        for (i, l) in self.levels.iter().enumerate() {
            for &n in &l.nodes {
                if let Some(slot) = out.get_mut(n as usize) {
                    *slot = Some(i);
                }
            }
        }
        out
    }

    /// The rides of every lift as undirected edges: one between every two stops of a lift, of
    /// [`Lift::ride_length`] over the floors between their levels. `level_of` is
    /// [`Layout::level_of`]; a stop on no level counts its place in `stops` instead.
    pub fn lift_edges(&self, level_of: &[Option<usize>]) -> Vec<GraphEdge> {
        let mut out = Vec::new();
        for lift in &self.lifts {
            let floor = |i: usize| level_of.get(lift.stops[i] as usize).copied().flatten();
            for i in 0..lift.stops.len() {
                for j in i + 1..lift.stops.len() {
                    let floors = match (floor(i), floor(j)) {
                        (Some(a), Some(b)) => a.abs_diff(b),
                        _ => j - i,
                    };
                    out.push(GraphEdge {
                        from: lift.stops[i],
                        to: lift.stops[j],
                        length: lift.ride_length(floors),
                        directed: false,
                    });
                }
            }
        }
        out
    }

    /// True when `a` and `b` are stops of one lift (the edge between them is a ride, made from
    /// the lift and never written as an edge of its own).
    pub fn is_ride(&self, a: NodeId, b: NodeId) -> bool {
        self.lifts
            .iter()
            .any(|l| a != b && l.stops.contains(&a) && l.stops.contains(&b))
    }

    /// The node pairs door `name` spans, or `None` when there is no such door.
    pub fn door(&self, name: &str) -> Option<&[(NodeId, NodeId)]> {
        self.doors
            .iter()
            .find(|d| d.name == name)
            .map(|d| d.edges.as_slice())
    }

    /// The zone called `name`.
    pub fn zone(&self, name: &str) -> Option<&Zone> {
        self.zones.iter().find(|z| z.name == name)
    }

    /// Places by name (the first of each name).
    pub fn places_by_name(&self) -> HashMap<&str, &Place> {
        let mut out = HashMap::new();
        for p in &self.places {
            out.entry(p.name.as_str()).or_insert(p);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_floors() -> Layout {
        Layout {
            levels: vec![
                Level {
                    name: "L1".into(),
                    nodes: vec![0, 1],
                },
                Level {
                    name: "L2".into(),
                    nodes: vec![2],
                },
                Level {
                    name: "L3".into(),
                    nodes: vec![3],
                },
            ],
            lifts: vec![Lift {
                id: "A".into(),
                stops: vec![1, 2, 3],
                boarding_time: 10.0,
                floor_time: 4.0,
                reference_speed: 0.5,
            }],
            ..Layout::default()
        }
    }

    #[test]
    fn rides_pay_boarding_once_and_time_per_floor() {
        let l = two_floors();
        let edges = l.lift_edges(&l.level_of(4));
        let got: Vec<_> = edges.iter().map(|e| (e.from, e.to, e.length)).collect();
        // 0.5 m/s · (10 s + floors · 4 s)
        assert_eq!(got, [(1, 2, 7.0), (1, 3, 9.0), (2, 3, 7.0)]);
        // Straight through is shorter than stopping on the way: the metric holds.
        assert!(got[1].2 < got[0].2 + got[2].2);
        assert!(l.is_ride(1, 3) && !l.is_ride(0, 1) && !l.is_ride(2, 2));
    }

    #[test]
    fn levels_and_lookups() {
        let mut l = two_floors();
        assert_eq!(l.level_of(5), [Some(0), Some(0), Some(1), Some(2), None]);
        l.doors.push(Door {
            name: "d".into(),
            edges: vec![(0, 1)],
        });
        assert_eq!(l.door("d"), Some(&[(0, 1)][..]));
        assert!(l.door("e").is_none());
        assert!(!l.is_empty() && Layout::default().is_empty());
        for k in PlaceKind::ALL {
            assert_eq!(PlaceKind::from_word(k.word()), Some(k));
        }
    }
}
