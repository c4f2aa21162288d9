//! Every message type against the official VDA 5050 2.0.0 schemas: what Baton builds validates,
//! what a vehicle (vda-5050-lib's virtual AGV) sends reads and validates, broken messages fail
//! with the field named, and every type survives a round trip.

use baton_vda5050::messages::*;
use baton_vda5050::schema::{self, Schemas};
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{json, Value};
use std::fmt::Debug;
use std::sync::OnceLock;

fn schemas() -> &'static Schemas {
    static SCHEMAS: OnceLock<Schemas> = OnceLock::new();
    SCHEMAS.get_or_init(Schemas::new)
}

/// Serializes `msg`, asserts it validates against `t`'s schema, and that it reads back equal.
fn check_valid_and_round_trip<T>(t: Topic, msg: &T) -> Value
where
    T: Serialize + DeserializeOwned + PartialEq + Debug,
{
    let v = serde_json::to_value(msg).unwrap();
    if let Err(errors) = schemas().validate(t, &v) {
        panic!(
            "{} does not validate:\n{}\n{v:#}",
            t.name(),
            errors.join("\n")
        );
    }
    assert!(schemas().is_valid(t, &v));
    let text = serde_json::to_string(msg).unwrap();
    let back: T = serde_json::from_str(&text).unwrap();
    assert_eq!(&back, msg, "{} round trip", t.name());
    v
}

/// The errors of `v` against `t`'s schema, which must not validate.
fn errors_of(t: Topic, v: &Value) -> Vec<String> {
    match schemas().validate(t, v) {
        Ok(()) => panic!("{} validated but should not:\n{v:#}", t.name()),
        Err(errors) => {
            assert!(!errors.is_empty());
            assert!(!schemas().is_valid(t, v));
            errors
        }
    }
}

fn assert_some_error(errors: &[String], pointer: &str, word: &str) {
    assert!(
        errors
            .iter()
            .any(|e| e.starts_with(&format!("{pointer}: ")) && e.contains(word)),
        "no error at {pointer} naming {word:?} in {errors:#?}"
    );
}

fn header(id: u32) -> Header {
    Header::new(id, "RobotCompany", "agv-001")
}

fn node(id: &str, seq: u32, x: f64, y: f64, released: bool, actions: Vec<Action>) -> Node {
    Node {
        node_id: id.into(),
        sequence_id: seq,
        node_description: None,
        released,
        node_position: Some(NodePosition {
            x,
            y,
            theta: Some(0.0),
            allowed_deviation_xy: Some(0.1),
            allowed_deviation_theta: None,
            map_id: "hall-1".into(),
            map_description: None,
        }),
        actions,
    }
}

fn edge(id: &str, seq: u32, from: &str, to: &str, released: bool) -> Edge {
    Edge {
        edge_id: id.into(),
        sequence_id: seq,
        edge_description: None,
        released,
        start_node_id: from.into(),
        end_node_id: to.into(),
        max_speed: Some(1.5),
        max_height: None,
        min_height: None,
        orientation: None,
        orientation_type: None,
        direction: None,
        rotation_allowed: Some(true),
        max_rotation_speed: None,
        length: Some(10.0),
        trajectory: None,
        actions: vec![],
    }
}

fn load_action(kind: &str, id: &str, item: &str) -> Action {
    Action {
        action_type: kind.into(),
        action_id: id.into(),
        action_description: Some(format!("{kind} item {item}")),
        blocking_type: BlockingType::Hard,
        action_parameters: vec![
            ActionParameter::new("loadId", item),
            ActionParameter::new("stationType", "floor"),
            ActionParameter::new("loadType", "EPAL"),
            ActionParameter::new("duration", 2.5),
        ],
    }
}

/// Three nodes on a map, two edges, a pick on the first node and a drop on the last; the last
/// edge and node are horizon.
fn order() -> Order {
    Order {
        header: header(7),
        order_id: "baton-r1-3".into(),
        order_update_id: 0,
        zone_set_id: None,
        nodes: vec![
            node(
                "s1",
                0,
                0.0,
                0.0,
                true,
                vec![load_action("pick", "r1-3-pick-42", "42")],
            ),
            node("s2", 2, 10.0, 0.0, true, vec![]),
            node(
                "s3",
                4,
                10.0,
                7.5,
                false,
                vec![load_action("drop", "r1-3-drop-42", "42")],
            ),
        ],
        edges: vec![
            edge("s1-s2", 1, "s1", "s2", true),
            edge("s2-s3", 3, "s2", "s3", false),
        ],
    }
}

fn instant(kind: &str, id: &str) -> Action {
    Action {
        action_type: kind.into(),
        action_id: id.into(),
        action_description: None,
        blocking_type: BlockingType::Hard,
        action_parameters: vec![],
    }
}

/// A state as vda-5050-lib 1.4.0's virtual AGV publishes it mid-order: the pick done, the load
/// on board, driving to the drop, with a warning and a vendor field the schema allows.
const VIRTUAL_AGV_STATE: &str = r#"{
    "headerId": 42,
    "timestamp": "2026-12-23T22:04:05.123Z",
    "version": "2.0.0",
    "manufacturer": "RobotCompany",
    "serialNumber": "agv-001",
    "orderId": "baton-r1-3",
    "orderUpdateId": 0,
    "lastNodeId": "s1",
    "lastNodeSequenceId": 0,
    "nodeStates": [
        {"nodeId": "s2", "sequenceId": 2, "released": true,
         "nodePosition": {"x": 10, "y": 0, "theta": 0, "allowedDeviationXy": 0.1, "mapId": "hall-1"}},
        {"nodeId": "s3", "sequenceId": 4, "released": false}
    ],
    "edgeStates": [
        {"edgeId": "s1-s2", "sequenceId": 1, "released": true},
        {"edgeId": "s2-s3", "sequenceId": 3, "released": false}
    ],
    "driving": true,
    "paused": false,
    "newBaseRequest": false,
    "distanceSinceLastNode": 3.2,
    "operatingMode": "AUTOMATIC",
    "agvPosition": {"x": 3.2, "y": 0.01, "theta": 0.0, "mapId": "hall-1",
                    "positionInitialized": true, "localizationScore": 0.98},
    "velocity": {"vx": 1.5, "vy": 0, "omega": 0},
    "loads": [
        {"loadId": "RFID_6b0e2c4a", "loadType": "EPAL",
         "loadDimensions": {"width": 1, "height": 1, "length": 1}, "weight": 14.7}
    ],
    "actionStates": [
        {"actionId": "r1-3-pick-42", "actionType": "pick", "actionStatus": "FINISHED",
         "resultDescription": "picked"},
        {"actionId": "r1-3-drop-42", "actionType": "drop", "actionStatus": "WAITING"}
    ],
    "batteryState": {"batteryCharge": 87.5, "batteryVoltage": 24.0, "charging": false,
                     "reach": 17500},
    "errors": [
        {"errorType": "batteryLowError", "errorLevel": "WARNING",
         "errorDescription": "battery below threshold",
         "errorReferences": [{"referenceKey": "batteryState.batteryCharge",
                              "referenceValue": "87.5"}]}
    ],
    "information": [{"infoType": "mode", "infoLevel": "INFO"}],
    "safetyState": {"eStop": "NONE", "fieldViolation": false},
    "vendorExtension": {"anything": true}
}"#;

fn virtual_agv_state() -> Value {
    serde_json::from_str(VIRTUAL_AGV_STATE).unwrap()
}

const FACTSHEET: &str = r#"{
    "headerId": 1,
    "timestamp": "2026-12-23T22:00:00.000Z",
    "version": "2.0.0",
    "manufacturer": "RobotCompany",
    "serialNumber": "agv-001",
    "typeSpecification": {
        "seriesName": "Virtual", "agvKinematic": "OMNI", "agvClass": "CARRIER",
        "maxLoadMass": 25, "localizationTypes": ["NATURAL"], "navigationTypes": ["AUTONOMOUS"]
    },
    "physicalParameters": {
        "speedMin": 0.01, "speedMax": 2.0, "accelerationMax": 1, "decelerationMax": 1,
        "heightMax": 1.2, "width": 0.8, "length": 1.2
    },
    "protocolLimits": {
        "maxStringLens": {"idLen": 64},
        "maxArrayLens": {"order.nodes": 100},
        "timing": {"minOrderInterval": 0.5, "minStateInterval": 0.1}
    },
    "protocolFeatures": {
        "optionalParameters": [],
        "agvActions": [{"actionType": "pick", "actionScopes": ["NODE"]}]
    },
    "agvGeometry": {},
    "loadSpecification": {
        "loadPositions": ["default"],
        "loadSets": [{"setName": "DEFAULT", "loadType": "EPAL", "maxWeigth": 20,
                      "pickTime": 2, "dropTime": 2}]
    }
}"#;

#[test]
fn every_embedded_schema_parses_and_compiles() {
    for t in Topic::ALL {
        let v: Value = serde_json::from_str(schema::source(t)).unwrap();
        assert_eq!(
            v["$schema"],
            "https://json-schema.org/draft/2020-12/schema",
            "{}",
            t.name()
        );
        assert_eq!(v["subtopic"], format!("/{}", t.name()));
    }
    let _ = Schemas::new();
    let _ = schemas();
}

#[test]
fn an_order_validates_and_round_trips() {
    let order = order();
    let v = check_valid_and_round_trip(Topic::Order, &order);
    // The wire shape: flattened camelCase header, upper-case enums, required lists always sent,
    // empty and absent optionals left out.
    assert_eq!(v["headerId"], 7);
    assert_eq!(v["version"], "2.0.0");
    assert_eq!(v["serialNumber"], "agv-001");
    assert!(v.get("header").is_none());
    assert!(v.get("zoneSetId").is_none());
    assert_eq!(v["nodes"][0]["nodePosition"]["mapId"], "hall-1");
    assert_eq!(v["nodes"][0]["nodePosition"]["allowedDeviationXy"], 0.1);
    assert_eq!(v["nodes"][0]["actions"][0]["blockingType"], "HARD");
    assert_eq!(
        v["nodes"][0]["actions"][0]["actionParameters"][0],
        json!({"key": "loadId", "value": "42"})
    );
    assert_eq!(v["nodes"][1]["actions"], json!([]));
    assert!(v["nodes"][1].get("nodeDescription").is_none());
    assert_eq!(v["edges"][1]["released"], false);
    assert_eq!(v["edges"][0]["actions"], json!([]));
    assert!(v["edges"][0].get("trajectory").is_none());
    assert!(baton_vda5050::timestamp::parse(v["timestamp"].as_str().unwrap()).is_some());
}

#[test]
fn an_order_with_every_optional_field_validates() {
    let mut order = order();
    order.zone_set_id = Some("zones-1".into());
    order.nodes[1].node_description = Some("between".into());
    let p = order.nodes[1].node_position.as_mut().unwrap();
    p.allowed_deviation_theta = Some(0.2);
    p.map_description = Some("ground floor".into());
    let e = &mut order.edges[0];
    e.edge_description = Some("aisle".into());
    e.max_height = Some(2.0);
    e.min_height = Some(0.1);
    e.orientation = Some(std::f64::consts::FRAC_PI_2);
    e.orientation_type = Some(OrientationType::Tangential);
    e.direction = Some("left".into());
    e.max_rotation_speed = Some(0.5);
    e.trajectory = Some(json!({
        "degree": 1,
        "knotVector": [0.0, 0.0, 1.0, 1.0],
        "controlPoints": [{"x": 0.0, "y": 0.0}, {"x": 10.0, "y": 0.0, "weight": 1.0}]
    }));
    e.actions = vec![Action {
        action_type: "beep".into(),
        action_id: "beep-1".into(),
        action_description: None,
        blocking_type: BlockingType::None,
        action_parameters: vec![
            ActionParameter::new("loud", true),
            ActionParameter::new("tones", json!([440, 880])),
        ],
    }];
    let v = check_valid_and_round_trip(Topic::Order, &order);
    assert_eq!(v["edges"][0]["orientationType"], "TANGENTIAL");
    assert_eq!(v["edges"][0]["actions"][0]["blockingType"], "NONE");
}

#[test]
fn instant_actions_validate_and_round_trip() {
    let msg = InstantActions {
        header: header(3),
        instant_actions: vec![
            instant("cancelOrder", "cancel-1"),
            instant("startPause", "pause-1"),
            instant("stopPause", "resume-1"),
        ],
    };
    let v = check_valid_and_round_trip(Topic::InstantActions, &msg);
    // Written as vda-5050-lib 1.4.0 reads it (see `InstantActions`).
    assert_eq!(v["instantActions"][0]["actionType"], "cancelOrder");
    assert!(v.get("actions").is_none());
    assert!(v["instantActions"][1].get("actionParameters").is_none());
    // The instantActions schema checks nothing inside that list: check each action against the
    // order schema's action definition instead, as the actions of a one-node order.
    let mut wrapped = serde_json::to_value(order()).unwrap();
    wrapped["nodes"][0]["actions"] = v["instantActions"].clone();
    if let Err(errors) = schemas().validate(Topic::Order, &wrapped) {
        panic!("instant actions are not valid actions: {errors:#?}");
    }
    // Read from the 2.0.0 text's name as well.
    let mut renamed = v;
    let list = renamed
        .as_object_mut()
        .unwrap()
        .remove("instantActions")
        .unwrap();
    renamed["actions"] = list;
    let back: InstantActions = serde_json::from_value(renamed).unwrap();
    assert_eq!(back, msg);
}

#[test]
fn connection_messages_validate_and_round_trip() {
    for (state, wire) in [
        (ConnectionState::Online, "ONLINE"),
        (ConnectionState::Offline, "OFFLINE"),
        (ConnectionState::ConnectionBroken, "CONNECTIONBROKEN"),
    ] {
        let msg = Connection {
            header: header(1),
            connection_state: state,
        };
        let v = check_valid_and_round_trip(Topic::Connection, &msg);
        assert_eq!(v["connectionState"], wire);
    }
}

#[test]
fn visualization_validates_and_round_trips() {
    let msg = Visualization {
        header: header(1000),
        agv_position: Some(AgvPosition {
            x: 3.2,
            y: -1.0,
            theta: -std::f64::consts::FRAC_PI_4,
            map_id: "hall-1".into(),
            map_description: None,
            position_initialized: true,
            localization_score: Some(0.9),
            deviation_range: Some(0.05),
        }),
        velocity: Some(Velocity {
            vx: Some(1.0),
            vy: Some(0.0),
            omega: None,
        }),
    };
    let v = check_valid_and_round_trip(Topic::Visualization, &msg);
    assert_eq!(v["agvPosition"]["positionInitialized"], true);
    let bare = Visualization {
        header: header(1001),
        agv_position: None,
        velocity: None,
    };
    check_valid_and_round_trip(Topic::Visualization, &bare);
}

#[test]
fn a_virtual_agv_state_reads_validates_and_round_trips() {
    let v = virtual_agv_state();
    if let Err(errors) = schemas().validate(Topic::State, &v) {
        panic!("the sample state does not validate: {errors:#?}");
    }
    let state: State = serde_json::from_value(v).unwrap();
    assert_eq!(state.header.header_id, 42);
    assert_eq!(state.header.serial_number, "agv-001");
    assert_eq!(state.operating_mode, OperatingMode::Automatic);
    assert!(state.driving);
    assert_eq!(state.paused, Some(false));
    assert_eq!(state.node_states.len(), 2);
    assert_eq!(state.node_states[0].node_position.as_ref().unwrap().x, 10.0);
    assert_eq!(
        state.node_states[0]
            .node_position
            .as_ref()
            .unwrap()
            .allowed_deviation_xy,
        Some(0.1)
    );
    assert!(state.node_states[1].node_position.is_none());
    let pos = state.agv_position.as_ref().unwrap();
    assert_eq!((pos.x, pos.y, pos.map_id.as_str()), (3.2, 0.01, "hall-1"));
    let loads = state.loads.as_ref().unwrap();
    assert_eq!(loads[0].load_type.as_deref(), Some("EPAL"));
    assert_eq!(loads[0].load_dimensions.as_ref().unwrap().height, Some(1.0));
    assert_eq!(state.action_states[0].action_status, ActionStatus::Finished);
    assert_eq!(state.action_states[1].action_status, ActionStatus::Waiting);
    assert_eq!(state.action_states[1].action_type.as_deref(), Some("drop"));
    assert_eq!(state.battery_state.battery_charge, 87.5);
    assert_eq!(state.battery_state.reach, Some(17500));
    assert_eq!(state.errors[0].error_level, ErrorLevel::Warning);
    assert_eq!(
        state.errors[0].error_references.as_ref().unwrap()[0].reference_key,
        "batteryState.batteryCharge"
    );
    assert_eq!(
        state.information.as_ref().unwrap()[0].info_level,
        InfoLevel::Info
    );
    assert_eq!(
        state.safety_state,
        SafetyState {
            e_stop: EStop::None,
            field_violation: false
        }
    );
    check_valid_and_round_trip(Topic::State, &state);
}

#[test]
fn an_idle_state_without_optional_fields_reads_and_validates() {
    let mut v = virtual_agv_state();
    let o = v.as_object_mut().unwrap();
    for key in [
        "paused",
        "newBaseRequest",
        "distanceSinceLastNode",
        "agvPosition",
        "velocity",
        "loads",
        "information",
        "vendorExtension",
    ] {
        o.remove(key);
    }
    o.insert("orderId".into(), json!(""));
    o.insert("lastNodeId".into(), json!(""));
    for key in ["nodeStates", "edgeStates", "actionStates", "errors"] {
        o.insert(key.into(), json!([]));
    }
    schemas().validate(Topic::State, &v).unwrap();
    let state: State = serde_json::from_value(v).unwrap();
    assert!(state.loads.is_none() && state.agv_position.is_none() && state.information.is_none());
    let back = check_valid_and_round_trip(Topic::State, &state);
    assert!(
        back.get("loads").is_none(),
        "no loads field: the vehicle cannot tell"
    );
}

#[test]
fn a_factsheet_reads_validates_and_round_trips() {
    let v: Value = serde_json::from_str(FACTSHEET).unwrap();
    schemas().validate(Topic::Factsheet, &v).unwrap();
    let f: Factsheet = serde_json::from_value(v).unwrap();
    let ts = f.type_specification.as_ref().unwrap();
    assert_eq!(ts.agv_kinematic, Some(AgvKinematic::Omni));
    assert_eq!(ts.agv_class, Some(AgvClass::Carrier));
    assert_eq!(ts.max_load_mass, Some(25.0));
    assert_eq!(f.physical_parameters.as_ref().unwrap().speed_max, Some(2.0));
    let ls = f.load_specification.as_ref().unwrap();
    assert_eq!(ls.load_positions, ["default"]);
    assert_eq!(ls.load_sets[0].load_type, "EPAL");
    assert_eq!(ls.load_sets[0].max_weight, Some(20.0));
    assert!(f.protocol_features.as_ref().unwrap()["agvActions"].is_array());
    let back = check_valid_and_round_trip(Topic::Factsheet, &f);
    assert_eq!(back["loadSpecification"]["loadSets"][0]["maxWeigth"], 20.0);
    // The text's spelling reads too.
    let text_spelling: LoadSet =
        serde_json::from_value(json!({"setName": "S", "loadType": "EPAL", "maxWeight": 5}))
            .unwrap();
    assert_eq!(text_spelling.max_weight, Some(5.0));
}

#[test]
fn an_empty_factsheet_reads_but_fails_the_schema() {
    // What vda-5050-lib's virtual AGV answers to factsheetRequest: the header only.
    let v = json!({
        "headerId": 2, "timestamp": "2026-12-23T22:00:00.000Z", "version": "2.0.0",
        "manufacturer": "RobotCompany", "serialNumber": "agv-001"
    });
    let f: Factsheet = serde_json::from_value(v.clone()).unwrap();
    assert!(f.type_specification.is_none() && f.load_specification.is_none());
    assert_eq!(f.header_id, Some(2));
    let errors = errors_of(Topic::Factsheet, &v);
    assert_some_error(&errors, "(root)", "typeSpecification");
    assert_some_error(&errors, "(root)", "loadSpecification");
}

#[test]
fn a_state_without_header_id_fails_naming_it() {
    let mut v = virtual_agv_state();
    v.as_object_mut().unwrap().remove("headerId");
    let errors = errors_of(Topic::State, &v);
    assert_some_error(&errors, "(root)", "headerId");
    assert!(serde_json::from_value::<State>(v).is_err());
}

#[test]
fn an_order_with_a_node_lacking_released_fails_naming_it() {
    let mut v = serde_json::to_value(order()).unwrap();
    v["nodes"][1].as_object_mut().unwrap().remove("released");
    let errors = errors_of(Topic::Order, &v);
    assert_some_error(&errors, "/nodes/1", "released");
    assert_eq!(errors.len(), 1, "{errors:#?}");
    assert!(serde_json::from_value::<Order>(v).is_err());
}

#[test]
fn wrong_enum_values_fail_naming_the_field() {
    let mut v = virtual_agv_state();
    v["operatingMode"] = json!("AUTOMATIK");
    assert_some_error(&errors_of(Topic::State, &v), "/operatingMode", "AUTOMATIK");
    assert!(serde_json::from_value::<State>(v).is_err());

    let mut v = virtual_agv_state();
    v["safetyState"]["eStop"] = json!("none");
    assert_some_error(&errors_of(Topic::State, &v), "/safetyState/eStop", "none");

    let mut v = serde_json::to_value(order()).unwrap();
    v["nodes"][0]["actions"][0]["blockingType"] = json!("hard");
    assert_some_error(
        &errors_of(Topic::Order, &v),
        "/nodes/0/actions/0/blockingType",
        "hard",
    );
    assert!(serde_json::from_value::<Order>(v).is_err());

    let mut v = serde_json::to_value(Connection {
        header: header(1),
        connection_state: ConnectionState::Online,
    })
    .unwrap();
    v["connectionState"] = json!("DISCONNECTED");
    assert_some_error(
        &errors_of(Topic::Connection, &v),
        "/connectionState",
        "DISCONNECTED",
    );
}

#[test]
fn wrong_types_and_timestamps_fail_naming_the_field() {
    let mut v = serde_json::to_value(order()).unwrap();
    v["orderUpdateId"] = json!(-1);
    v["nodes"][2]["nodePosition"]["x"] = json!("ten");
    v["timestamp"] = json!("23.12.2026 22:04");
    let errors = errors_of(Topic::Order, &v);
    assert_some_error(&errors, "/orderUpdateId", "-1");
    assert_some_error(&errors, "/nodes/2/nodePosition/x", "ten");
    assert_some_error(&errors, "/timestamp", "23.12.2026");
    assert_eq!(errors.len(), 3, "{errors:#?}");
}

#[test]
fn a_paused_action_reads_but_fails_the_official_state_schema() {
    // A schema quirk pinned down: PAUSED is in the 2.0.0 text but not in the schema's enum.
    let mut v = virtual_agv_state();
    v["actionStates"][1]["actionStatus"] = json!("PAUSED");
    assert_some_error(
        &errors_of(Topic::State, &v),
        "/actionStates/1/actionStatus",
        "PAUSED",
    );
    let state: State = serde_json::from_value(v).unwrap();
    assert_eq!(state.action_states[1].action_status, ActionStatus::Paused);
}

#[test]
fn a_node_state_echoed_without_theta_reads_but_fails_the_official_state_schema() {
    // Another quirk: the state schema wants theta in nodeStates' positions, the order does not.
    let mut v = virtual_agv_state();
    v["nodeStates"][0]["nodePosition"]
        .as_object_mut()
        .unwrap()
        .remove("theta");
    assert_some_error(
        &errors_of(Topic::State, &v),
        "/nodeStates/0/nodePosition",
        "theta",
    );
    let state: State = serde_json::from_value(v).unwrap();
    assert_eq!(
        state.node_states[0].node_position.as_ref().unwrap().theta,
        None
    );
}

#[test]
fn topics_of_a_robot() {
    let t = topic(DEFAULT_INTERFACE, "RobotCompany", "agv-001", Topic::State);
    assert_eq!(t, "uagv/v2/RobotCompany/agv-001/state");
    assert_eq!(
        parse_topic(&t),
        Some((
            "uagv".into(),
            "RobotCompany".into(),
            "agv-001".into(),
            Topic::State
        ))
    );
    assert_eq!(VERSION, "2.0.0");
    for t in Topic::ALL {
        assert_eq!(
            t.published_by_master_control(),
            matches!(t, Topic::Order | Topic::InstantActions)
        );
    }
}
