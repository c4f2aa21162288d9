//! Reading `robots[].zone`: a zone name from the map's `zones`, or an explicit list of node ids,
//! and the rule that a zone-bound robot starts and ends inside its zone. Robots bound to the
//! same zone share one [`ZoneMap`] (its distances are computed once per distinct zone).

use super::decode::{idx, type_name, Obj, Sink};
use super::error::code;
use super::read_map::MapRead;
use crate::map::{Map, NodeId, ZoneMap};
use serde_json::Value;
use std::collections::HashMap;
use std::sync::Arc;

/// The distinct zones read so far, by name (`Some`) or node list (`None`).
#[derive(Default)]
pub(super) struct Zones {
    seen: HashMap<(Option<String>, Vec<NodeId>), Arc<ZoneMap>>,
}

impl Zones {
    /// Field `zone` of robot object `o`: `Ok(None)` when absent, `Err(())` when wrong (the
    /// problems are in `sink`).
    pub(super) fn read(
        &mut self,
        o: &Obj<'_>,
        map: &MapRead,
        sink: &mut Sink,
    ) -> Result<Option<Arc<ZoneMap>>, ()> {
        let Some(v) = o.value("zone") else {
            return Ok(None);
        };
        let path = o.at("zone");
        let (name, nodes) = match v {
            Value::String(name) => (Some(name.clone()), named(name, &path, map, sink)?),
            Value::Array(list) => (None, listed(list, &path, map, sink)?),
            other => {
                let reason = format!(
                    "`zone` must be a zone name or a list of node ids, found {}",
                    type_name(other)
                );
                let hint = "write a name from the map's `zones`, or a list such as [\"a\", \"b\"]";
                sink.push(code::WRONG_TYPE, &path, reason, hint);
                return Err(());
            }
        };
        let Some(base) = map.map.clone() else {
            return Err(());
        };
        let mut key_nodes = nodes.clone();
        key_nodes.sort_unstable();
        key_nodes.dedup();
        let z = self
            .seen
            .entry((name.clone(), key_nodes))
            .or_insert_with(|| Arc::new(ZoneMap::new(base, name, nodes)));
        Ok(Some(z.clone()))
    }
}

/// The nodes of the map's zone called `name`.
fn named(name: &str, path: &str, map: &MapRead, sink: &mut Sink) -> Result<Vec<NodeId>, ()> {
    let Some(m) = map.map.as_deref() else {
        return Err(());
    };
    let zones = m.layout().map(|l| l.zones.as_slice()).unwrap_or_default();
    if let Some(z) = zones.iter().find(|z| z.name == name) {
        return Ok(z.nodes.clone());
    }
    let reason = format!("\"{name}\" is not a zone of the map");
    let hint = if zones.is_empty() {
        "the map has no `zones`: list the robot's nodes instead, or add the zone to the map".into()
    } else {
        let names: Vec<&str> = zones.iter().map(|z| z.name.as_str()).collect();
        format!("use one of the map's zones: {}", names.join(", "))
    };
    sink.push(code::UNKNOWN_ZONE, path, reason, hint);
    Err(())
}

/// An explicit zone: a non-empty list of known node ids.
fn listed(list: &[Value], path: &str, map: &MapRead, sink: &mut Sink) -> Result<Vec<NodeId>, ()> {
    if list.is_empty() {
        let reason = "`zone` lists no nodes, so the robot could go nowhere";
        sink.push(
            code::INVALID_VALUE,
            path,
            reason,
            "list the nodes the robot may drive, or leave `zone` out",
        );
        return Err(());
    }
    let mut out = Vec::with_capacity(list.len());
    let mut ok = true;
    for (j, v) in list.iter().enumerate() {
        match map.element(v, &idx(path, j), sink) {
            Some(n) => out.push(n),
            None => ok = false,
        }
    }
    if ok {
        Ok(out)
    } else {
        Err(())
    }
}

/// A zone-bound robot's start and station lie in its zone.
pub(super) fn check_inside(
    o: &Obj<'_>,
    zone: &ZoneMap,
    start: Option<NodeId>,
    end: Option<NodeId>,
    sink: &mut Sink,
) {
    for (k, n) in [("start", start), ("end", end)] {
        if let Some(n) = n.filter(|&n| !zone.contains(n)) {
            let what = if k == "start" { "starts" } else { "ends" };
            let reason = format!(
                "the robot {what} at \"{}\", outside its {}",
                zone.name(n),
                zone.label()
            );
            sink.push(
                code::OUTSIDE_ZONE,
                &o.at(k),
                reason,
                format!("move `{k}` into the zone, or add the node to the zone"),
            );
        }
    }
}
