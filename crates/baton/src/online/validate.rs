//! What the online planner refuses, in one place: [`request`] judges a new request against the
//! map, the fleet and the clock, and every refusal of the planner is a [`RequestError`] that
//! names its field and says why. The planner calls [`request`] before it plans; the server calls
//! it before it logs a request and maps each variant to its API error code.
//!
//! The rules of a request, in the order they are judged: pickup and dropoff are nodes of the
//! map; `earliest` and `latest` are finite; the window is not inverted; it has not passed
//! already (a hard one always, a soft one when [`Judge::Server`]); the size is at least 1 and,
//! when [`Judge::Server`], at most the largest capacity in the fleet (at least 1, so a fleet
//! still empty may take requests; the planner itself rejects an item no working robot can
//! carry, with that reason);
//! the durations are finite and ≥ 0; `pickup_latest` is not before `earliest` and
//! `dropoff_earliest` not after `latest`; the id is new.

use crate::map::NodeId;
use crate::model::{Item, Scenario, WindowKind};
use crate::units::Time;

/// A request or call the planner refused; nothing was changed. [`RequestError::field`] names the
/// offending field and [`RequestError::reason`] says why; it displays as `field: reason`.
#[derive(Clone, Debug, PartialEq)]
pub enum RequestError {
    /// A node index beyond the map (`pickup`, `dropoff`, a robot's `start` or `end`).
    NotANode {
        /// The field.
        field: &'static str,
    },
    /// `earliest` or `latest` is NaN or infinite.
    NotFinite {
        /// The field.
        field: &'static str,
    },
    /// `latest` is before `earliest`.
    InvertedWindow {
        /// The window's start.
        earliest: Time,
        /// The window's end, before its start.
        latest: Time,
    },
    /// The window ended before now.
    PastWindow {
        /// The window's end.
        latest: Time,
        /// The planner's time.
        now: Time,
        /// The window is hard (a soft one is refused only under [`Judge::Server`]).
        hard: bool,
    },
    /// The size is 0, or larger than every robot's capacity.
    Size {
        /// The size asked for.
        size: u32,
        /// The largest capacity in the fleet (0 for an empty fleet).
        largest: u32,
    },
    /// A pickup or dropoff duration is NaN, infinite or negative.
    BadDuration {
        /// The field.
        field: &'static str,
    },
    /// `pickup_latest` is before `earliest`.
    PickupBeforeWindow,
    /// `dropoff_earliest` is after `latest`.
    DropoffAfterWindow,
    /// An item with this id exists already.
    DuplicateItem {
        /// The id.
        id: String,
    },
    /// No item has this index.
    NoSuchItem,
    /// The item cannot be cancelled in its state.
    NotCancellable {
        /// Its state in a word (`delivered`, `lost`, …).
        state: &'static str,
    },
    /// A joining robot's capacity is 0.
    ZeroCapacity,
    /// A joining robot's speed is not a finite number > 0.
    BadSpeed,
    /// A joining robot carries items.
    NotEmpty,
    /// A robot with this id exists already.
    DuplicateRobot {
        /// The id.
        id: String,
    },
    /// A new map with other nodes than the old one.
    OtherNodes,
    /// A joining zone-bound robot's start or end outside its zone.
    OutsideZone {
        /// `start` or `end`.
        field: &'static str,
    },
}

impl RequestError {
    /// The offending field.
    pub fn field(&self) -> &'static str {
        match self {
            RequestError::NotANode { field }
            | RequestError::NotFinite { field }
            | RequestError::BadDuration { field }
            | RequestError::OutsideZone { field } => field,
            RequestError::InvertedWindow { .. } | RequestError::PastWindow { .. } => "latest",
            RequestError::Size { .. } => "size",
            RequestError::PickupBeforeWindow => "pickup_latest",
            RequestError::DropoffAfterWindow => "dropoff_earliest",
            RequestError::DuplicateItem { .. } | RequestError::DuplicateRobot { .. } => "id",
            RequestError::NoSuchItem | RequestError::NotCancellable { .. } => "item",
            RequestError::ZeroCapacity => "capacity",
            RequestError::BadSpeed => "speed",
            RequestError::NotEmpty => "carrying",
            RequestError::OtherNodes => "map",
        }
    }

    /// Why, in words.
    pub fn reason(&self) -> String {
        match self {
            RequestError::NotANode { .. } => "not a node of the map".into(),
            RequestError::NotFinite { .. } => "must be a finite time".into(),
            RequestError::InvertedWindow { .. } => {
                "earlier than earliest: the window is inverted".into()
            }
            RequestError::PastWindow { hard: true, .. } => {
                "already past: a hard window must end in the future".into()
            }
            RequestError::PastWindow { hard: false, .. } => {
                "already past: the window must end in the future".into()
            }
            RequestError::Size { size: 0, .. } => "must be at least 1".into(),
            RequestError::Size { size, largest } => {
                format!("{size} exceeds the capacity of every robot (largest {largest})")
            }
            RequestError::BadDuration { .. } => "must be a finite duration ≥ 0".into(),
            RequestError::PickupBeforeWindow => "earlier than earliest".into(),
            RequestError::DropoffAfterWindow => "later than latest".into(),
            RequestError::DuplicateItem { id } => format!("an item with id {id:?} exists already"),
            RequestError::NoSuchItem => "no such item".into(),
            RequestError::NotCancellable { state } => {
                format!("cannot cancel an item that is {state}")
            }
            RequestError::ZeroCapacity => "must be at least 1".into(),
            RequestError::BadSpeed => "must be a finite number > 0".into(),
            RequestError::NotEmpty => "a robot joins empty".into(),
            RequestError::DuplicateRobot { id } => format!("a robot with id {id:?} exists already"),
            RequestError::OtherNodes => "the new map must have the same nodes".into(),
            RequestError::OutsideZone { .. } => "outside the robot's zone".into(),
        }
    }
}

impl std::fmt::Display for RequestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field(), self.reason())
    }
}

impl std::error::Error for RequestError {}

/// Whose rules judge a request: the two differ on requests that can be answered but not served.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Judge {
    /// The planner's own rules: a soft window already past is planned, to be delivered late at
    /// its cost (the simulator releases such requests), and an item larger than every robot is
    /// not an error but a request the planner rejects, with that reason (as the paper's
    /// planner answers every request).
    Planner,
    /// The server's rules: every window must end in the future and the size must fit some
    /// robot (a person asking for a delivery already late, or larger than the fleet, has made a
    /// mistake the API names).
    Server,
}

/// Judges a new request `it` against the scenario's map, fleet and items at time `now` (see the
/// module docs for the rules and their order).
///
/// # Errors
/// The first rule the request breaks.
pub fn request(sc: &Scenario, now: Time, it: &Item, judge: Judge) -> Result<(), RequestError> {
    request_fields(sc, now, it, judge)?;
    if sc.items.iter().any(|m| m.id == it.id) {
        return Err(RequestError::DuplicateItem { id: it.id.clone() });
    }
    Ok(())
}

/// [`request`] but for the check that the id is new, for a caller that keeps the ids in a set
/// (the online planner: the scan over every item grows with the item count).
pub fn request_fields(
    sc: &Scenario,
    now: Time,
    it: &Item,
    judge: Judge,
) -> Result<(), RequestError> {
    let n = sc.map.len() as NodeId;
    if it.pickup >= n {
        return Err(RequestError::NotANode { field: "pickup" });
    }
    if it.dropoff >= n {
        return Err(RequestError::NotANode { field: "dropoff" });
    }
    for (field, v) in [("earliest", it.earliest), ("latest", it.latest)] {
        if !v.is_finite() {
            return Err(RequestError::NotFinite { field });
        }
    }
    if it.latest < it.earliest {
        return Err(RequestError::InvertedWindow {
            earliest: it.earliest,
            latest: it.latest,
        });
    }
    let hard = it.windows.unwrap_or(sc.params.windows) == WindowKind::Hard;
    if (hard || judge == Judge::Server) && it.latest < now {
        return Err(RequestError::PastWindow {
            latest: it.latest,
            now,
            hard,
        });
    }
    let largest = sc.robots.iter().map(|r| r.capacity).max().unwrap_or(0);
    if it.size == 0 || (judge == Judge::Server && it.size > largest.max(1)) {
        return Err(RequestError::Size {
            size: it.size,
            largest,
        });
    }
    for (field, v) in [
        ("pickup_duration", it.pickup_duration),
        ("dropoff_duration", it.dropoff_duration),
    ] {
        if v.is_some_and(|d| !d.is_finite() || d < Time::ZERO) {
            return Err(RequestError::BadDuration { field });
        }
    }
    if it.pickup_latest.is_some_and(|p| p < it.earliest) {
        return Err(RequestError::PickupBeforeWindow);
    }
    if it.dropoff_earliest.is_some_and(|d| d > it.latest) {
        return Err(RequestError::DropoffAfterWindow);
    }
    Ok(())
}
