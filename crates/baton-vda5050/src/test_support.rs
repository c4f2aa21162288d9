//! Builders shared by the crate's unit tests: a corridor map and a vehicle's `state` message.

use crate::messages::{ActionState, ActionStatus, State};
use baton::map::{GraphEdge, GraphMap};

/// The nodes `names` in a row along x, 10 m apart, each joined to the next.
pub fn corridor(names: &[&str]) -> GraphMap {
    let nodes = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.to_string(), i as f64 * 10.0, 0.0))
        .collect();
    let edges = (1..names.len() as u32)
        .map(|i| GraphEdge {
            from: i - 1,
            to: i,
            length: 10.0,
            directed: false,
        })
        .collect();
    GraphMap::new(nodes, edges)
}

/// A state of vehicle `s` in order `order`, its last node `node` (sequence `seq`), standing at
/// (`x`, 0) on map `m`, with these action states. Tests change the other fields directly.
pub fn state(
    header: u32,
    order: &str,
    node: &str,
    seq: u32,
    x: f64,
    acts: &[(&str, ActionStatus)],
) -> State {
    let mut st: State = serde_json::from_value(serde_json::json!({
        "headerId": header, "timestamp": "2026-01-01T00:00:00.00Z", "version": "2.0.0",
        "manufacturer": "x", "serialNumber": "s", "orderId": order, "orderUpdateId": 0,
        "lastNodeId": node, "lastNodeSequenceId": seq, "nodeStates": [], "edgeStates": [],
        "driving": false, "actionStates": [],
        "agvPosition": {"x": x, "y": 0.0, "theta": 0.0, "mapId": "m", "positionInitialized": true},
        "batteryState": {"batteryCharge": 90.0, "charging": false}, "operatingMode": "AUTOMATIC",
        "errors": [], "safetyState": {"eStop": "NONE", "fieldViolation": false}
    }))
    .expect("a valid state");
    st.action_states = acts
        .iter()
        .map(|&(id, s)| ActionState {
            action_id: id.into(),
            action_type: None,
            action_description: None,
            action_status: s,
            result_description: None,
        })
        .collect();
    st
}
