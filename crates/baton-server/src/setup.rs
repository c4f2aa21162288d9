//! Reading what a server starts with: a map file and a fleet file, combined into a scenario
//! (map, parameters, robots, no items) and validated by `baton::format::read_scenario`, so
//! every problem of both files is reported at once with its code and field.
//!
//! - Map file: a `baton-scenario/1` `map` object (`{"kind": "graph", "nodes": …}`), or a whole
//!   scenario, whose `map` and `params` are used.
//! - Fleet file: `{"params": {…}, "robots": [{"id", "start", "end", "capacity", "speed",
//!   "budget"}]}` with robots as in `baton-scenario/1` (`end` is the robot's station). Its
//!   `params`, when given, win over the map file's. A robot's `vda5050` object and the
//!   top-level `vda5050` object configure the VDA 5050 bridge (docs/vda5050.md) and are not
//!   part of the scenario.

use crate::ids::id_problem;
use baton::format::{read_scenario, FieldError, FormatError};
use baton::model::Scenario;
use serde_json::{json, Value};

/// The built-in office floor (`examples/office-map.json`).
pub const OFFICE_MAP: &str = include_str!("../../../examples/office-map.json");
/// The built-in demo fleet (`examples/office-fleet.json`).
pub const OFFICE_FLEET: &str = include_str!("../../../examples/office-fleet.json");

/// Why the files could not be used.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// A file is not JSON.
    #[error("{file} is not JSON: {why}")]
    NotJson {
        /// Which file.
        file: String,
        /// Why.
        why: String,
    },
    /// The combined scenario is invalid.
    #[error("the map and fleet do not make a valid scenario:\n{0}")]
    Invalid(FormatError),
}

fn parse(file: &str, text: &str) -> Result<Value, SetupError> {
    serde_json::from_str(text).map_err(|e| SetupError::NotJson {
        file: file.to_string(),
        why: e.to_string(),
    })
}

/// The scenario for a map file's text and a fleet file's text.
///
/// # Errors
/// Either file is not JSON, or together they break `baton-scenario/1`.
pub fn scenario(map_text: &str, fleet_text: &str) -> Result<Scenario, SetupError> {
    let map = parse("the map file", map_text)?;
    let fleet = parse("the fleet file", fleet_text)?;
    let (map_obj, mut params) = if map.get("format").is_some() {
        (
            map.get("map").cloned().unwrap_or(Value::Null),
            map.get("params").cloned(),
        )
    } else {
        (map, None)
    };
    if let Some(p) = fleet.get("params") {
        params = Some(p.clone());
    }
    // A robot's `vda5050` object is the VDA 5050 bridge's (crates/baton-vda5050), not the
    // scenario's: the bridge reads it from the same file.
    let mut robots = fleet.get("robots").cloned().unwrap_or(json!([]));
    for r in robots.as_array_mut().into_iter().flatten() {
        if let Some(o) = r.as_object_mut() {
            o.remove("vda5050");
        }
    }
    let mut doc = json!({
        "format": baton::format::SCENARIO_FORMAT,
        "map": map_obj,
        "robots": robots,
        "items": [],
    });
    if let Some(p) = params {
        doc["params"] = p;
    }
    // Robot ids follow the server's one id grammar (they appear in URLs and logs), which is
    // stricter than the scenario format's; both kinds of problem are reported together.
    let mut errors: Vec<FieldError> = Vec::new();
    for (i, r) in doc["robots"].as_array().into_iter().flatten().enumerate() {
        if let Some(why) = r.get("id").and_then(Value::as_str).and_then(id_problem) {
            errors.push(FieldError::new(
                "invalid_value",
                format!("robots[{i}].id"),
                format!("the robot id {why}"),
                "use ASCII letters, digits, `-`, `_` and `.` (no `..`), 1 to 64 characters",
            ));
        }
    }
    match read_scenario(&doc.to_string()) {
        Ok(sc) if errors.is_empty() => Ok(sc),
        Ok(_) => Err(SetupError::Invalid(FormatError { errors })),
        Err(mut e) => {
            e.errors.extend(errors);
            Err(SetupError::Invalid(e))
        }
    }
}

/// The demo: the office floor and its four robots.
pub fn demo_scenario() -> Scenario {
    // The built-in files are tested below; this cannot fail.
    scenario(OFFICE_MAP, OFFICE_FLEET).unwrap_or_else(|e| panic!("built-in demo files: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_demo_files_make_a_scenario() {
        let sc = scenario(OFFICE_MAP, OFFICE_FLEET).unwrap();
        assert_eq!(sc.map.len(), 30);
        assert_eq!(sc.robots.len(), 4);
        assert!(sc.map.node("kitchen").is_some() && sc.map.node("R101").is_some());
    }

    #[test]
    fn every_problem_of_both_files_is_reported() {
        let fleet = r#"{"robots": [{"id": "a", "start": "nowhere", "capacity": 0, "speed": 1}]}"#;
        let SetupError::Invalid(e) = scenario(OFFICE_MAP, fleet).unwrap_err() else {
            panic!("expected an invalid scenario");
        };
        assert!(e.has("unknown_node", "robots[0].start"));
        assert!(e.has("invalid_value", "robots[0].capacity"));
    }

    #[test]
    fn vda5050_objects_are_not_part_of_the_scenario() {
        let fleet = r#"{"vda5050": {"mapId": "office"}, "robots": [
            {"id": "agv-1", "start": "dock", "capacity": 1, "speed": 1,
             "vda5050": {"manufacturer": "acme", "serialNumber": "0001"}}]}"#;
        let sc = scenario(OFFICE_MAP, fleet).unwrap();
        assert_eq!(sc.robots.len(), 1);
        assert_eq!(sc.robots[0].id, "agv-1");
    }

    #[test]
    fn fleet_robot_ids_follow_the_id_grammar() {
        let fleet = r#"{"robots": [
            {"id": "ok-1", "start": "dock", "capacity": 1, "speed": 1},
            {"id": "bot-1 ", "start": "dock", "capacity": 1, "speed": 1},
            {"id": "..", "start": "dock", "capacity": 1, "speed": 1}]}"#;
        let SetupError::Invalid(e) = scenario(OFFICE_MAP, fleet).unwrap_err() else {
            panic!("expected an invalid scenario");
        };
        assert!(!e.has("invalid_value", "robots[0].id"));
        assert!(e.has("invalid_value", "robots[1].id"));
        assert!(e.has("invalid_value", "robots[2].id"));
        // With another problem of the file, both are reported.
        let fleet = r#"{"robots": [{"id": "a b", "start": "nowhere", "capacity": 1, "speed": 1}]}"#;
        let SetupError::Invalid(e) = scenario(OFFICE_MAP, fleet).unwrap_err() else {
            panic!("expected an invalid scenario");
        };
        assert!(e.has("unknown_node", "robots[0].start"));
        assert!(e.has("invalid_value", "robots[0].id"));
    }
}
