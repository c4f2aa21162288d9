//! The `baton-scenario/1` reader: JSON text to a validated [`Scenario`], or every problem at once.
//!
//! The text is parsed to a [`serde_json::Value`] first and then walked section by section, each
//! field decoded on its own, so one bad field never hides the next. A scenario is built only when
//! nothing at all was wrong.

use super::bounds::{
    MAX_BUDGET, MAX_CAPACITY, MAX_DURATION, MAX_ITEMS, MAX_PRICE, MAX_ROBOTS, MAX_SPEED, MIN_SPEED,
};
use super::decode::{check_format, parse, Obj, Sink};
use super::error::{code, FormatError};
use super::feasible::check_feasible;
use super::read_map::{read_map, MapRead};
use super::read_zone::{check_inside, Zones};
use super::wire::{ChooserWire, WindowsWire, SCENARIO_FORMAT};
use crate::model::{Item, ItemIdx, Params, Robot, Scenario, TransferChooser, WindowKind};
use crate::units::{Dist, Time};
use std::collections::HashMap;

const WINDOWS: &str = "\"hard\", \"soft\"";

/// Reads and validates a `baton-scenario/1` file.
///
/// # Errors
/// Every problem found, each with a code, field path, reason and hint (see
/// [`crate::format::code`]).
pub fn read_scenario(json: &str) -> Result<Scenario, FormatError> {
    let mut sink = Sink::default();
    let got = read(json, &mut sink);
    sink.finish(got, "scenario")
}

fn read(json: &str, sink: &mut Sink) -> Option<Scenario> {
    let value = parse(json, sink)?;
    let root = Obj::new(&value, String::new(), "a scenario", sink)?;
    if !check_format(&root, SCENARIO_FORMAT, sink) {
        return None;
    }
    let map = read_map(&root, sink);
    let params = read_params(&root, sink);
    let items = read_items(&root, &map, sink);
    let robots = read_robots(&root, &map, &items, sink);
    check_sizes(&items, &robots, sink);
    if !sink.errors.is_empty() {
        return None;
    }
    let sc = Scenario {
        map: map.map?,
        transfer_points: map.transfer_points,
        stations: map.stations,
        params: params?,
        robots: robots.list.into_iter().collect::<Option<_>>()?,
        items: items.list.into_iter().collect::<Option<_>>()?,
    };
    // Only a scenario whose every field is right can be asked what its distances allow.
    check_feasible(&sc, sink);
    sink.errors.is_empty().then_some(sc)
}

fn window_kind(w: WindowsWire) -> WindowKind {
    match w {
        WindowsWire::Hard => WindowKind::Hard,
        WindowsWire::Soft => WindowKind::Soft,
    }
}

/// `params`, every field defaulting to [`Params::default`].
fn read_params(root: &Obj<'_>, sink: &mut Sink) -> Option<Params> {
    let mut p = Params::default();
    let Some(o) = root
        .value("params")
        .and_then(|_| root.object("params", false, "the parameters", sink))
    else {
        // Absent: all defaults. Present but not an object: the error is already recorded.
        return root.value("params").is_none().then_some(p);
    };
    let before = sink.len();
    let set = |k: &str, max: f64, slot: &mut f64, sink: &mut Sink| {
        if let Some(x) = o.non_negative(k, false, max, sink) {
            *slot = x;
        }
    };
    set("k_late", MAX_PRICE, &mut p.k_late, sink);
    set("distance_cost", MAX_PRICE, &mut p.distance_cost, sink);
    set("transfer_cost", MAX_PRICE, &mut p.transfer_cost, sink);
    set("robot_fixed_cost", MAX_PRICE, &mut p.robot_fixed_cost, sink);
    set(
        "retrieve_duration",
        MAX_DURATION,
        &mut p.retrieve_duration.0,
        sink,
    );
    set(
        "deliver_duration",
        MAX_DURATION,
        &mut p.deliver_duration.0,
        sink,
    );
    set(
        "transfer_duration",
        MAX_DURATION,
        &mut p.transfer_duration.0,
        sink,
    );
    if let Some(w) = o.word::<WindowsWire>("windows", false, WINDOWS, sink) {
        p.windows = window_kind(w);
    }
    if let Some(c) =
        o.word::<ChooserWire>("transfer_chooser", false, "\"paper\", \"meeting\"", sink)
    {
        p.chooser = match c {
            ChooserWire::Paper => TransferChooser::Paper,
            ChooserWire::Meeting => TransferChooser::Meeting,
        };
    }
    (sink.len() == before).then_some(p)
}

/// Items as read, aligned with the `items` array.
struct Items {
    /// Each item, `None` when it had errors.
    list: Vec<Option<Item>>,
    /// Index of each decoded id (its first use).
    index: HashMap<String, ItemIdx>,
    /// Size of each item (1 when missing or invalid) and whether `size` was written.
    sizes: Vec<(u32, bool)>,
}

fn read_items(root: &Obj<'_>, map: &MapRead, sink: &mut Sink) -> Items {
    let list = root
        .objects("items", true, "an item", sink)
        .filter(|l| root.count("items", l.len(), MAX_ITEMS, "items", sink))
        .unwrap_or_default();
    let mut out = Items {
        list: Vec::with_capacity(list.len()),
        index: HashMap::new(),
        sizes: Vec::new(),
    };
    for (i, o) in list.iter().enumerate() {
        let item = o.as_ref().and_then(|o| {
            let id = o.id("id", true, sink);
            if let Some(id) = id {
                match out.index.get(id) {
                    Some(first) => {
                        let reason = format!("item id \"{id}\" is already used by items[{first}]");
                        sink.push(
                            code::DUPLICATE_ID,
                            &o.at("id"),
                            reason,
                            "give every item its own id",
                        );
                    }
                    None => {
                        out.index.insert(id.to_string(), i);
                    }
                }
            }
            let size = o.whole("size", false, 1, MAX_CAPACITY, sink);
            out.sizes.push((size.unwrap_or(1) as u32, size.is_some()));
            item(o, id, size, map, sink)
        });
        if o.is_none() {
            out.sizes.push((1, false));
        }
        out.list.push(item);
    }
    out
}

fn item(
    o: &Obj<'_>,
    id: Option<&str>,
    size: Option<u64>,
    map: &MapRead,
    sink: &mut Sink,
) -> Option<Item> {
    let pickup = map.field(o, "pickup", true, sink);
    let dropoff = map.field(o, "dropoff", true, sink);
    let earliest = o.time("earliest", true, sink);
    let latest = o.time("latest", true, sink);
    let release = o.time("release", false, sink);
    let pickup_latest = o.time("pickup_latest", false, sink);
    let dropoff_earliest = o.time("dropoff_earliest", false, sink);
    let pickup_duration = o.non_negative("pickup_duration", false, MAX_DURATION, sink);
    let dropoff_duration = o.non_negative("dropoff_duration", false, MAX_DURATION, sink);
    let windows = o.word::<WindowsWire>("windows", false, WINDOWS, sink);
    let mut inverted = |k: &str, reason: String, hint: &str| {
        sink.push(code::INVERTED_WINDOW, &o.at(k), reason, hint)
    };
    if let (Some(e), Some(l)) = (earliest, latest) {
        if l < e {
            let reason = format!("`latest` ({l}) is before `earliest` ({e})");
            inverted(
                "latest",
                reason,
                "make `latest` at least `earliest` (are they swapped?)",
            );
        }
    }
    if let (Some(e), Some(p)) = (earliest, pickup_latest) {
        if p < e {
            let reason = format!("`pickup_latest` ({p}) is before `earliest` ({e})");
            inverted(
                "pickup_latest",
                reason,
                "make `pickup_latest` at least `earliest`, or leave it out",
            );
        }
    }
    if let (Some(l), Some(d)) = (latest, dropoff_earliest) {
        if d > l {
            let reason = format!("`dropoff_earliest` ({d}) is after `latest` ({l})");
            inverted(
                "dropoff_earliest",
                reason,
                "make `dropoff_earliest` at most `latest`, or leave it out",
            );
        }
    }
    // A bad optional field left `None` here, but it also recorded an error, so no scenario is built.
    Some(Item {
        id: id?.to_string(),
        pickup: pickup?,
        dropoff: dropoff?,
        earliest: Time(earliest?),
        latest: Time(latest?),
        release: Time(release.unwrap_or(0.0)),
        size: size.unwrap_or(1) as u32,
        pickup_latest: pickup_latest.map(Time),
        dropoff_earliest: dropoff_earliest.map(Time),
        pickup_duration: pickup_duration.map(Time),
        dropoff_duration: dropoff_duration.map(Time),
        windows: windows.map(window_kind),
    })
}

/// Robots as read, aligned with the `robots` array.
struct Robots {
    list: Vec<Option<Robot>>,
    /// Largest valid capacity, when any robot has one.
    max_capacity: Option<u32>,
}

fn read_robots(root: &Obj<'_>, map: &MapRead, items: &Items, sink: &mut Sink) -> Robots {
    let list = root
        .objects("robots", true, "a robot", sink)
        .filter(|l| root.count("robots", l.len(), MAX_ROBOTS, "robots", sink))
        .unwrap_or_default();
    let mut out = Robots {
        list: Vec::with_capacity(list.len()),
        max_capacity: None,
    };
    let mut ids: HashMap<&str, usize> = HashMap::new();
    // Which robot (by path) has each item aboard at the start.
    let mut aboard: HashMap<ItemIdx, String> = HashMap::new();
    let mut zones = Zones::default();
    for (i, o) in list.iter().enumerate() {
        let Some(o) = o else {
            out.list.push(None);
            continue;
        };
        let id = o.id("id", true, sink);
        if let Some(id) = id {
            if let Some(first) = ids.get(id) {
                let reason = format!("robot id \"{id}\" is already used by robots[{first}]");
                sink.push(
                    code::DUPLICATE_ID,
                    &o.at("id"),
                    reason,
                    "give every robot its own id",
                );
            } else {
                ids.insert(id, i);
            }
        }
        let start = map.field(o, "start", true, sink);
        let end = map.field(o, "end", false, sink);
        let capacity = o
            .whole("capacity", true, 1, MAX_CAPACITY, sink)
            .map(|c| c as u32);
        let speed = o.positive("speed", true, MIN_SPEED, MAX_SPEED, sink);
        let budget = o.non_negative("budget", false, MAX_BUDGET, sink);
        let available_from = o.time("available_from", false, sink);
        let end_latest = o.time("end_latest", false, sink);
        if let Some(c) = capacity {
            out.max_capacity = Some(out.max_capacity.map_or(c, |m| m.max(c)));
        }
        if let Some(l) = end_latest {
            let from = available_from.unwrap_or(0.0);
            if l < from {
                let reason =
                    format!("`end_latest` ({l}) is before the robot is available ({from})");
                sink.push(
                    code::INVERTED_WINDOW,
                    &o.at("end_latest"),
                    reason,
                    "make `end_latest` at least `available_from`",
                );
            }
        }
        let carrying = carrying(o, capacity, items, &mut aboard, sink);
        let zone = zones.read(o, map, sink);
        if let Ok(Some(z)) = &zone {
            check_inside(o, z, start, end, sink);
        }
        let robot = (|| {
            Some(Robot {
                id: id?.to_string(),
                start: start?,
                end,
                capacity: capacity?,
                speed: speed?,
                budget: Dist(budget.unwrap_or(0.0)),
                available_from: Time(available_from.unwrap_or(0.0)),
                end_latest: end_latest.map(Time),
                carrying: carrying?,
                zone: zone.ok()?,
            })
        })();
        out.list.push(robot);
    }
    out
}

/// `carrying` of one robot: known items, each aboard one robot only, fitting its capacity.
fn carrying(
    o: &Obj<'_>,
    capacity: Option<u32>,
    items: &Items,
    aboard: &mut HashMap<ItemIdx, String>,
    sink: &mut Sink,
) -> Option<Vec<ItemIdx>> {
    let Some(list) = o.array("carrying", false, sink) else {
        return o.value("carrying").is_none().then(Vec::new);
    };
    let base = o.at("carrying");
    let mut out = Vec::with_capacity(list.len());
    let mut ok = true;
    for (j, v) in list.iter().enumerate() {
        let path = super::decode::idx(&base, j);
        let Some(name) = v.as_str() else {
            let reason = format!(
                "an item id must be a string, found {}",
                super::decode::type_name(v)
            );
            sink.push(
                code::WRONG_TYPE,
                &path,
                reason,
                "write the item id in quotes",
            );
            ok = false;
            continue;
        };
        let Some(&m) = items.index.get(name) else {
            let reason = format!("\"{name}\" is not the id of any item");
            sink.push(
                code::UNKNOWN_ITEM,
                &path,
                reason,
                "list only ids from `items`",
            );
            ok = false;
            continue;
        };
        if let Some(first) = aboard.get(&m) {
            let reason = format!("item \"{name}\" is already aboard at {first}");
            sink.push(
                code::CARRIED_TWICE,
                &path,
                reason,
                "an item starts aboard one robot at most; remove one of them",
            );
            ok = false;
            continue;
        }
        aboard.insert(m, path);
        out.push(m);
    }
    let load: u64 = out
        .iter()
        .map(|&m| items.sizes.get(m).map_or(1, |s| s.0) as u64)
        .sum();
    if let Some(c) = capacity {
        if load > c as u64 {
            let reason =
                format!("the items aboard take {load} units of room, but `capacity` is {c}");
            sink.push(
                code::OVER_CAPACITY,
                &base,
                reason,
                "carry fewer items, or raise `capacity`",
            );
            ok = false;
        }
    }
    ok.then_some(out)
}

/// Items bigger than every robot can never be carried: an error, not a silent rejection.
fn check_sizes(items: &Items, robots: &Robots, sink: &mut Sink) {
    let Some(max) = robots.max_capacity else {
        return;
    };
    for (i, &(size, written)) in items.sizes.iter().enumerate() {
        if written && size > max {
            let path = format!("items[{i}].size");
            let reason = format!(
                "`size` is {size}, but the largest robot capacity is {max}: no robot can carry it"
            );
            sink.push(
                code::CANNOT_CARRY,
                &path,
                reason,
                "make the item smaller, or add a robot with enough capacity",
            );
        }
    }
}
