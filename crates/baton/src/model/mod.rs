//! The problem: robots, items (pickup-and-delivery requests), cost parameters, and the scenario
//! that bundles them with a map.
//!
//! Domain types carry no serde: files are read by [`crate::format`] into these. Ids are dense
//! indices (`RobotIdx`, `ItemIdx`); the user-facing string ids stay on the structs.

mod bridge;

pub use bridge::{can_bridge, share_a_node, zone_groups};

use crate::map::{Map, Metric, NodeId, ZoneMap};
use crate::units::{Dist, Time};
use std::sync::Arc;

/// Index of a robot in [`Scenario::robots`].
pub type RobotIdx = usize;
/// Index of an item in [`Scenario::items`].
pub type ItemIdx = usize;

/// Whether an item's deadline may be missed at a price (soft) or not at all (hard).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WindowKind {
    /// Deliver no later than `latest`; an item no robot can serve in time is rejected.
    Hard,
    /// Late deliveries are allowed and cost `k_late` per time unit past `latest`.
    Soft,
}

/// How transfer points are chosen (see [`crate::transfer`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransferChooser {
    /// The paper's: the first node of leg `a → b` that lies on a shortest path `c → d`.
    Paper,
    /// Nodes of least combined detour near both legs, each priced by the total cost it gives.
    Meeting,
}

/// Cost and duration parameters shared by the whole scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// Default window kind for items that do not override it.
    pub windows: WindowKind,
    /// Price per time unit of lateness (soft windows).
    pub k_late: f64,
    /// Price per distance unit driven.
    pub distance_cost: f64,
    /// Price per transfer (one TransferSend/TransferReceive pair).
    pub transfer_cost: f64,
    /// Price per robot that does any work (for the "fewest vehicles" objective).
    pub robot_fixed_cost: f64,
    /// Default Retrieve duration.
    pub retrieve_duration: Time,
    /// Default Deliver duration.
    pub deliver_duration: Time,
    /// Duration of both halves of a transfer.
    pub transfer_duration: Time,
    /// Transfer-point chooser.
    pub chooser: TransferChooser,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            windows: WindowKind::Soft,
            k_late: 50.0,
            distance_cost: 1.0,
            transfer_cost: 4.0,
            robot_fixed_cost: 0.0,
            retrieve_duration: Time::ZERO,
            deliver_duration: Time::ZERO,
            transfer_duration: Time::ZERO,
            chooser: TransferChooser::Paper,
        }
    }
}

/// A robot of the fleet.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// User-facing id.
    pub id: String,
    /// Where its plan starts (`r_L`).
    pub start: NodeId,
    /// Its station (`r_E`), or `None`: the End is the wildcard location.
    pub end: Option<NodeId>,
    /// Capacity in item sizes (`r_C`, ≥ 1).
    pub capacity: u32,
    /// Distance units per time unit (> 0).
    pub speed: f64,
    /// Transfer budget `r_B`: how far from its planned path it will consider a hand-over.
    pub budget: Dist,
    /// When the Start happens.
    pub available_from: Time,
    /// Latest time the End may happen (a depot's horizon); always a hard limit.
    pub end_latest: Option<Time>,
    /// Items aboard at the start; each becomes a `carried` zero-duration Retrieve.
    pub carrying: Vec<ItemIdx>,
    /// The zone it is bound to (`None`: the whole map). A zoned robot acts only at nodes of its
    /// zone and drives only inside it ([`Scenario::metric`]); its start and station lie in it.
    /// Robots bound to the same zone share one [`ZoneMap`], built against [`Scenario::map`]
    /// (rebuild it with [`ZoneMap::on`] when the map changes).
    pub zone: Option<Arc<ZoneMap>>,
}

/// One pickup-and-delivery request.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// User-facing id.
    pub id: String,
    /// Pickup node (`m_P`).
    pub pickup: NodeId,
    /// Dropoff node (`m_D`); equal to pickup for a single-location task.
    pub dropoff: NodeId,
    /// Earliest pickup (`m_S`); every action moving the item happens at or after it.
    pub earliest: Time,
    /// Latest delivery (`m_E`).
    pub latest: Time,
    /// When the request becomes known.
    pub release: Time,
    /// Room it takes toward capacity.
    pub size: u32,
    /// Retrieve no later than this (hard windows only).
    pub pickup_latest: Option<Time>,
    /// Deliver no earlier than this.
    pub dropoff_earliest: Option<Time>,
    /// Replaces [`Params::retrieve_duration`] for this item.
    pub pickup_duration: Option<Time>,
    /// Replaces [`Params::deliver_duration`] for this item.
    pub dropoff_duration: Option<Time>,
    /// Replaces [`Params::windows`] for this item.
    pub windows: Option<WindowKind>,
}

impl Item {
    /// An item of size 1 to move from `pickup` to `dropoff` within `[earliest, latest]`, known
    /// from time 0, with the scenario's window kind and durations and no further bounds. Set
    /// the other fields with struct update syntax:
    /// `Item { size: 2, ..Item::new("m1", 0, 5, Time(0.0), Time(10.0)) }`.
    pub fn new(
        id: impl Into<String>,
        pickup: NodeId,
        dropoff: NodeId,
        earliest: Time,
        latest: Time,
    ) -> Item {
        Item {
            id: id.into(),
            pickup,
            dropoff,
            earliest,
            latest,
            release: Time::ZERO,
            size: 1,
            pickup_latest: None,
            dropoff_earliest: None,
            pickup_duration: None,
            dropoff_duration: None,
            windows: None,
        }
    }
}

/// A complete problem: map, parameters, fleet and requests.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The map.
    pub map: Arc<dyn Map>,
    /// Nodes where transfers may happen (`None`: anywhere).
    pub transfer_points: Option<Vec<NodeId>>,
    /// Stations, sorted: nodes where an item may wait between a hand-over's two halves (a
    /// locker, a mail room), so a TransferReceive there may come any time after its
    /// TransferSend is done (`t_receive ≥ t_send + send duration`); elsewhere the two halves
    /// are simultaneous. Empty: hand-overs are simultaneous everywhere (the paper's).
    pub stations: Vec<NodeId>,
    /// Cost and durations.
    pub params: Params,
    /// The fleet.
    pub robots: Vec<Robot>,
    /// The requests.
    pub items: Vec<Item>,
}

impl Scenario {
    /// The window kind in force for an item.
    #[inline]
    pub fn window_kind(&self, m: ItemIdx) -> WindowKind {
        self.items[m].windows.unwrap_or(self.params.windows)
    }
    /// Retrieve duration of an item.
    #[inline]
    pub fn retrieve_duration(&self, m: ItemIdx) -> Time {
        self.items[m]
            .pickup_duration
            .unwrap_or(self.params.retrieve_duration)
    }
    /// Deliver duration of an item.
    #[inline]
    pub fn deliver_duration(&self, m: ItemIdx) -> Time {
        self.items[m]
            .dropoff_duration
            .unwrap_or(self.params.deliver_duration)
    }
    /// True when `loc` is a station (see [`Scenario::stations`]).
    #[inline]
    pub fn is_station(&self, loc: Option<NodeId>) -> bool {
        !self.stations.is_empty() && loc.is_some_and(|n| self.stations.binary_search(&n).is_ok())
    }
    /// Robot `r`'s distances: the map's, or its zone's for a zoned robot (see [`ZoneMap`]:
    /// never shorter than the map's, so `Map::dist` stays a lower bound for every robot).
    /// Everything that times or prices a robot's own legs reads this.
    #[inline]
    pub fn metric(&self, r: RobotIdx) -> Metric<'_> {
        Metric::of(self.robot_map(r))
    }
    /// [`Scenario::metric`] for hot loops: `base` (the map's metric, made once by the caller)
    /// for an unzoned robot, so unzoned scenarios pay one field test and nothing else.
    #[inline(always)]
    pub fn metric_with<'a>(&'a self, r: RobotIdx, base: Metric<'a>) -> Metric<'a> {
        match &self.robots[r].zone {
            None => base,
            Some(z) => Metric::of(&**z),
        }
    }
    /// Robot `r`'s map: the scenario's, or its zone's.
    #[inline]
    pub fn robot_map(&self, r: RobotIdx) -> &dyn Map {
        match &self.robots[r].zone {
            None => &*self.map,
            Some(z) => &**z,
        }
    }
    /// Whether robot `r` may act at `loc` (the wildcard is everywhere).
    #[inline]
    pub fn may_visit(&self, r: RobotIdx, loc: Option<NodeId>) -> bool {
        match (&self.robots[r].zone, loc) {
            (Some(z), Some(n)) => z.contains(n),
            _ => true,
        }
    }
    /// True when some robot is bound to a zone.
    pub fn has_zones(&self) -> bool {
        self.robots.iter().any(|r| r.zone.is_some())
    }
    /// Looks a robot up by id.
    pub fn robot_index(&self, id: &str) -> Option<RobotIdx> {
        self.robots.iter().position(|r| r.id == id)
    }
    /// Looks an item up by id.
    pub fn item_index(&self, id: &str) -> Option<ItemIdx> {
        self.items.iter().position(|m| m.id == id)
    }
}
