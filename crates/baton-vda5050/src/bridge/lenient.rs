//! The official 2.0.0 state schema refuses two things the specification's text allows; a
//! vehicle that sends them is not ignored for it (`schemas/README.md` lists the schemas'
//! defects).

use crate::messages::Topic;
#[cfg(test)]
use crate::schema::Schemas;

/// `v` with what the official 2.0.0 state schema wrongly refuses made acceptable to it, so
/// that a vehicle is not ignored for following the specification's text
/// (`schemas/README.md`): an action `PAUSED` (the schema's enum lacks it, section 6.11 has it)
/// and a node position echoed without `theta` in `nodeStates` (optional in the text).
pub(super) fn without_known_defects(kind: Topic, v: &serde_json::Value) -> serde_json::Value {
    let mut v = v.clone();
    if kind != Topic::State {
        return v;
    }
    if let Some(list) = v.get_mut("actionStates").and_then(|a| a.as_array_mut()) {
        for a in list {
            if a.get("actionStatus").and_then(|s| s.as_str()) == Some("PAUSED") {
                a["actionStatus"] = serde_json::Value::from("RUNNING");
            }
        }
    }
    if let Some(list) = v.get_mut("nodeStates").and_then(|a| a.as_array_mut()) {
        for n in list {
            if let Some(p) = n.get_mut("nodePosition").and_then(|p| p.as_object_mut()) {
                p.entry("theta").or_insert(serde_json::Value::from(0.0));
            }
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A paused vehicle's state, as the text allows it and the official schema refuses it.
    #[test]
    fn a_paused_state_is_taken_and_other_violations_are_not() {
        let schemas = Schemas::new();
        let st = serde_json::json!({
            "headerId": 3, "timestamp": "2026-12-23T22:00:00.000Z", "version": "2.0.0",
            "manufacturer": "m", "serialNumber": "s", "orderId": "o", "orderUpdateId": 0,
            "lastNodeId": "n1", "lastNodeSequenceId": 2, "driving": false, "paused": true,
            "operatingMode": "AUTOMATIC",
            "nodeStates": [{"nodeId": "n2", "sequenceId": 4, "released": true,
                            "nodePosition": {"x": 1.0, "y": 2.0, "mapId": "m"}}],
            "edgeStates": [],
            "actionStates": [{"actionId": "a7", "actionType": "pick", "actionStatus": "PAUSED"}],
            "batteryState": {"batteryCharge": 80.0, "charging": false},
            "errors": [], "safetyState": {"eStop": "NONE", "fieldViolation": false}
        });
        assert!(
            !schemas.is_valid(Topic::State, &st),
            "the official schema refuses it"
        );
        assert!(schemas.is_valid(Topic::State, &without_known_defects(Topic::State, &st)));
        let mut bad = st.clone();
        bad["driving"] = serde_json::Value::from("yes");
        assert!(!schemas.is_valid(Topic::State, &without_known_defects(Topic::State, &bad)));
    }
}
