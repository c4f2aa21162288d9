//! The `baton-scenario/1` wire types: what a scenario file looks like, field for field. The
//! writer fills these from a [`crate::model::Scenario`]; the reader ([`super::read`]) walks the
//! same fields in a parsed JSON value so it can report every problem at once.

use serde::{Deserialize, Serialize, Serializer};

/// The format tag scenario files carry.
pub const SCENARIO_FORMAT: &str = "baton-scenario/1";

/// A number as written: whole values without a fractional part (`12`, not `12.0`); infinite
/// values (which JSON cannot hold) as the largest finite number of that sign.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Num(pub f64);

impl Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // 2^53: beyond it not every whole number is representable, so keep the float form.
        const EXACT: f64 = 9_007_199_254_740_992.0;
        let x = self.0;
        if x.is_nan() {
            s.serialize_none()
        } else if x.is_infinite() {
            s.serialize_f64(if x > 0.0 { f64::MAX } else { f64::MIN })
        } else if x.fract() == 0.0 && x.abs() < EXACT && !(x == 0.0 && x.is_sign_negative()) {
            s.serialize_i64(x as i64)
        } else {
            s.serialize_f64(x)
        }
    }
}

/// A whole scenario file.
#[derive(Debug, Serialize)]
pub(super) struct ScenarioWire {
    pub format: &'static str,
    pub map: MapWire,
    pub params: ParamsWire,
    pub robots: Vec<RobotWire>,
    pub items: Vec<ItemWire>,
}

/// `map`: one of three shapes, plus the optional transfer points.
#[derive(Debug, Serialize)]
pub(super) struct MapWire {
    #[serde(flatten)]
    pub shape: MapShape,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transfer_points: Option<Vec<String>>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub stations: Vec<String>,
    #[serde(flatten)]
    pub building: BuildingWire,
}

/// A graph map's building fields (docs/formats.md, Buildings); each left out when empty.
#[derive(Debug, Default, Serialize)]
pub(super) struct BuildingWire {
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub levels: Vec<LevelWire>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub lifts: Vec<LiftWire>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub doors: Vec<DoorWire>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub zones: Vec<ZoneWire>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub places: Vec<PlaceWire>,
}

/// One level and its nodes.
#[derive(Debug, Serialize)]
pub(super) struct LevelWire {
    pub name: String,
    pub nodes: Vec<String>,
}

/// One lift: its stops and times.
#[derive(Debug, Serialize)]
pub(super) struct LiftWire {
    pub id: String,
    pub stops: Vec<String>,
    pub boarding_time: Num,
    pub floor_time: Num,
    pub reference_speed: Num,
}

/// One door and the node pairs of its edges.
#[derive(Debug, Serialize)]
pub(super) struct DoorWire {
    pub name: String,
    pub edges: Vec<[String; 2]>,
}

/// One zone and its nodes.
#[derive(Debug, Serialize)]
pub(super) struct ZoneWire {
    pub name: String,
    pub nodes: Vec<String>,
}

/// One named place.
#[derive(Debug, Serialize)]
pub(super) struct PlaceWire {
    pub name: String,
    pub node: String,
    pub kind: &'static str,
}

/// The `kind` of a map and its own fields.
#[derive(Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub(super) enum MapShape {
    Grid {
        width: u32,
        height: u32,
        block: Num,
    },
    Euclidean {
        nodes: Vec<NodeWire>,
    },
    Graph {
        nodes: Vec<NodeWire>,
        edges: Vec<EdgeWire>,
    },
}

/// Words accepted for `map.kind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(super) enum MapKindWire {
    Grid,
    Euclidean,
    Graph,
}

/// A named point of a Euclidean or graph map.
#[derive(Debug, Serialize)]
pub(super) struct NodeWire {
    pub id: String,
    pub x: Num,
    pub y: Num,
}

/// An edge of a graph map, between node ids.
#[derive(Debug, Serialize)]
pub(super) struct EdgeWire {
    pub from: String,
    pub to: String,
    pub length: Num,
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub directed: bool,
}

/// `hard` or `soft`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(super) enum WindowsWire {
    Hard,
    Soft,
}

/// `paper` or `meeting`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(super) enum ChooserWire {
    Paper,
    Meeting,
}

/// `params`; the writer always writes every field, so a file does not change meaning when the
/// defaults do.
#[derive(Debug, Serialize)]
pub(super) struct ParamsWire {
    pub windows: WindowsWire,
    pub k_late: Num,
    pub distance_cost: Num,
    pub transfer_cost: Num,
    pub robot_fixed_cost: Num,
    pub retrieve_duration: Num,
    pub deliver_duration: Num,
    pub transfer_duration: Num,
    pub transfer_chooser: ChooserWire,
}

/// One robot.
#[derive(Debug, Serialize)]
pub(super) struct RobotWire {
    pub id: String,
    pub start: String,
    /// Written even when `null`: a station-less robot is a choice worth seeing.
    pub end: Option<String>,
    pub capacity: u32,
    pub speed: Num,
    pub budget: Num,
    #[serde(skip_serializing_if = "is_zero")]
    pub available_from: Num,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_latest: Option<Num>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub carrying: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zone: Option<ZoneRefWire>,
}

/// A robot's zone: a named zone of the map, or its nodes.
#[derive(Debug, Serialize)]
#[serde(untagged)]
pub(super) enum ZoneRefWire {
    Name(String),
    Nodes(Vec<String>),
}

/// One item.
#[derive(Debug, Serialize)]
pub(super) struct ItemWire {
    pub id: String,
    pub pickup: String,
    pub dropoff: String,
    pub earliest: Num,
    pub latest: Num,
    pub release: Num,
    #[serde(skip_serializing_if = "is_one")]
    pub size: u32,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pickup_latest: Option<Num>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dropoff_earliest: Option<Num>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pickup_duration: Option<Num>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dropoff_duration: Option<Num>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub windows: Option<WindowsWire>,
}

fn is_zero(x: &Num) -> bool {
    x.0 == 0.0
}

fn is_one(n: &u32) -> bool {
    *n == 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_written_compactly() {
        let w = |x: f64| serde_json::to_string(&Num(x)).unwrap();
        assert_eq!(w(12.0), "12");
        assert_eq!(w(-3.0), "-3");
        assert_eq!(w(0.25), "0.25");
        assert_eq!(w(-0.0), "-0.0");
        assert_eq!(w(f64::INFINITY), "1.7976931348623157e+308");
        assert_eq!(w(f64::NAN), "null");
        assert_eq!(w(1e300), "1e+300");
    }
}
