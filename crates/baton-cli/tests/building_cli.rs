//! `baton generate building` and `baton import rmf-nav-graph` end to end: the files they write
//! solve and check, and a malformed navigation graph exits 2 naming its lines.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};

mod common;
use common::exec;

fn rmf(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../bench/data/rmf")
        .join(name)
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Solves and checks `sc` in `dir`; returns what `check` printed.
fn solve_and_check(dir: &Path, sc: &Path) -> String {
    let plan = dir.join("plan.json");
    exec(&[
        "solve",
        sc.to_str().unwrap(),
        "--out",
        plan.to_str().unwrap(),
    ])
    .expect(0);
    exec(&["check", sc.to_str().unwrap(), plan.to_str().unwrap()])
        .expect(0)
        .stdout
}

#[test]
fn the_office_graph_imports_and_a_delivery_from_pantry_solves_and_checks() {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("office.json");
    let file = rmf("office_nav.yaml");
    let run = exec(&[
        "import",
        "rmf-nav-graph",
        file.to_str().unwrap(),
        "--out",
        sc.to_str().unwrap(),
    ]);
    let run = run.expect(0);
    assert!(
        run.stderr
            .contains("24 nodes, 27 edges, 1 levels, 0 lifts, 2 doors"),
        "{}",
        run.stderr
    );
    let mut doc = read_json(&sc);
    assert_eq!(
        doc["name"],
        "building (Open-RMF navigation graph, imported by baton import)"
    );
    doc["items"] = json!([{ "id": "coke", "pickup": "pantry", "dropoff": "hardware_2", "earliest": 0, "latest": 600 }]);
    std::fs::write(&sc, doc.to_string()).unwrap();
    let checked = solve_and_check(dir.path(), &sc);
    assert!(checked.starts_with("valid plan"), "{checked}");
    // One level of the two-level fixture: no lift.
    let one = exec(&[
        "import",
        "rmf-nav-graph",
        rmf("two_levels.yaml").to_str().unwrap(),
        "--level",
        "L2",
    ]);
    let one = one.expect(0);
    assert!(
        one.stderr.contains("5 nodes") && one.stderr.contains("0 lifts"),
        "{}",
        one.stderr
    );
}

#[test]
fn a_malformed_navigation_graph_exits_2_with_every_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.yaml");
    let text = "levels:\n  L1:\n    vertices:\n    - [0, 0, {name: a}]\n    - [x, 1, {name: b}]\n    lanes:\n    - [0, 7, {}]\n";
    std::fs::write(&bad, text).unwrap();
    let run = exec(&["import", "rmf-nav-graph", bad.to_str().unwrap()]).expect(2);
    assert!(
        run.stderr
            .contains("not a valid Open-RMF navigation graph file (2 problems)"),
        "{}",
        run.stderr
    );
    assert!(
        run.stderr
            .contains("line 5: [not_a_number] levels.L1.vertices[1][0]"),
        "{}",
        run.stderr
    );
    assert!(
        run.stderr
            .contains("line 7: [unknown_task] levels.L1.lanes[0][1]"),
        "{}",
        run.stderr
    );
    let run = exec(&[
        "import",
        "rmf-nav-graph",
        bad.to_str().unwrap(),
        "--level",
        "L9",
    ])
    .expect(2);
    assert!(run.stderr.contains("L9"), "{}", run.stderr);
}

#[test]
fn a_generated_tower_solves_and_checks_and_names_floor_bound_zones() {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("tower.json");
    let args = [
        "generate", "building", "--floors", "3", "--robots", "4", "--items", "12",
    ];
    let mut args: Vec<&str> = args.to_vec();
    args.extend_from_slice(&[
        "--lift-robots",
        "1",
        "--seed",
        "2",
        "--out",
        sc.to_str().unwrap(),
    ]);
    exec(&args).expect(0);
    let doc = read_json(&sc);
    let zones: Vec<Value> = doc["robots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["zone"].clone())
        .collect();
    assert_eq!(zones, [Value::Null, json!("F2"), json!("F3"), json!("F1")]);
    assert_eq!(doc["map"]["levels"].as_array().unwrap().len(), 3);
    assert_eq!(doc["map"]["lifts"].as_array().unwrap().len(), 2);
    let checked = solve_and_check(dir.path(), &sc);
    assert!(checked.starts_with("valid plan"), "{checked}");
    let run = exec(&[
        "generate",
        "building",
        "--floors",
        "2",
        "--robots",
        "2",
        "--items",
        "1",
        "--lift-robots",
        "3",
    ]);
    assert!(run.expect(2).stderr.contains("--lift-robots"));
}
