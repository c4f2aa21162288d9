//! The `baton` binary end to end: generate → solve → check, and what every command does with bad
//! input (exit 2 and a message naming the problem, never a panic).

use serde_json::Value;
use std::path::{Path, PathBuf};
use tempfile::TempDir;

mod common;
use common::exec;

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn write_json(path: &Path, v: &Value) {
    std::fs::write(path, serde_json::to_string_pretty(v).unwrap()).unwrap();
}

/// A small scenario of the paper's kind in a fresh directory.
fn generated(extra: &[&str]) -> (TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("scenario.json");
    let mut args = vec!["generate", "grid", "--items", "24", "--robots", "8"];
    args.extend_from_slice(&["--seed", "7", "--out", sc.to_str().unwrap()]);
    args.extend_from_slice(extra);
    exec(&args).expect(0);
    (dir, sc)
}

/// The value of a `name value` summary line.
fn printed(text: &str, name: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with(name))
        .unwrap_or_else(|| panic!("no `{name}` line in:\n{text}"));
    let value = line.trim_start()[name.len()..].split_whitespace().next();
    value
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no number in `{line}`"))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * 1f64.max(a.abs()).max(b.abs())
}

/// Solves `sc` into `plan`, checks it, and compares what each step printed with the plan file.
fn round_trip(sc: &Path, plan: &Path, solve_flags: &[&str]) -> Value {
    let mut args = vec![
        "solve",
        sc.to_str().unwrap(),
        "--out",
        plan.to_str().unwrap(),
    ];
    args.extend_from_slice(solve_flags);
    let solved = exec(&args).expect(0);
    assert!(solved.stdout.is_empty(), "the plan went to --out");
    let file = read_json(plan);
    assert_eq!(file["format"], "baton-plan/1");
    let cost = file["summary"]["cost"].as_f64().unwrap();
    assert!(close(printed(&solved.stderr, "cost"), cost));
    assert!(solved.stderr.contains("lower bound"), "{}", solved.stderr);
    assert!(solved.stderr.contains("planning"), "{}", solved.stderr);

    let checked = exec(&["check", sc.to_str().unwrap(), plan.to_str().unwrap()]).expect(0);
    assert!(
        checked.stdout.starts_with("valid plan"),
        "{}",
        checked.stdout
    );
    assert!(
        close(printed(&checked.stdout, "cost"), cost),
        "check printed another cost than the plan's summary ({cost}):\n{}",
        checked.stdout
    );
    for total in ["transfers", "delivered", "rejected", "robots used"] {
        let key = total.replace(' ', "_");
        assert_eq!(
            printed(&checked.stdout, total),
            file["summary"][&key].as_f64().unwrap(),
            "{total}"
        );
    }
    file
}

#[test]
fn generate_solve_check_with_transfers() {
    let (dir, sc) = generated(&[]);
    let plan = round_trip(&sc, &dir.path().join("plan.json"), &[]);
    assert_eq!(plan["summary"]["delivered"], 24);
    let solved = exec(&["solve", sc.to_str().unwrap()]).expect(0);
    assert!(
        solved.stderr.contains("cost / bound = "),
        "{}",
        solved.stderr
    );
}

#[test]
fn generate_solve_check_without_transfers() {
    let (dir, sc) = generated(&[]);
    let plan = round_trip(&sc, &dir.path().join("plan.json"), &["--no-transfers"]);
    assert_eq!(plan["summary"]["transfers"], 0);
    assert_eq!(plan["summary"]["delivered"], 24);
}

#[test]
fn hard_windows_list_each_rejection_with_its_reason() {
    let (dir, sc) = generated(&["--hard", "--chooser", "meeting"]);
    let scenario = read_json(&sc);
    assert_eq!(scenario["params"]["windows"], "hard");
    assert_eq!(scenario["params"]["transfer_chooser"], "meeting");
    let plan_path = dir.path().join("plan.json");
    let plan = round_trip(&sc, &plan_path, &[]);
    let rejected = plan["rejected"].as_array().unwrap();
    // Many of the paper's items cannot be on time at all: hard windows reject them.
    assert!(!rejected.is_empty());
    let solved = exec(&[
        "solve",
        sc.to_str().unwrap(),
        "-o",
        plan_path.to_str().unwrap(),
    ]);
    let solved = solved.expect(0);
    assert!(solved.stderr.contains("rejected items:"));
    for id in rejected {
        let line = format!("  {}: ", id.as_str().unwrap());
        assert!(solved.stderr.contains(&line), "{line}\n{}", solved.stderr);
    }
}

#[test]
fn generating_is_deterministic_and_writes_stdout_without_out() {
    let (_dir, sc) = generated(&[]);
    let args = [
        "generate", "grid", "--items", "24", "--robots", "8", "--seed", "7",
    ];
    let run = exec(&args).expect(0);
    assert_eq!(run.stdout, std::fs::read_to_string(&sc).unwrap());
    let other = exec(&[
        "generate", "grid", "--items", "24", "--robots", "8", "--seed", "8",
    ]);
    assert_ne!(other.expect(0).stdout, run.stdout);
    let paper: Value = serde_json::from_str(&exec(&args[..4]).expect(0).stdout).unwrap();
    assert_eq!(paper["robots"].as_array().unwrap().len(), 80);
}

#[test]
fn shipped_examples_solve_and_check() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["tiny-grid.json", "office.json", "euclid-hard.json"] {
        round_trip(&example(name), &dir.path().join(name), &[]);
    }
}

#[test]
fn a_planned_schedule_is_also_a_valid_history() {
    let (dir, sc) = generated(&[]);
    let plan = dir.path().join("plan.json");
    round_trip(&sc, &plan, &[]);
    let run = exec(&[
        "check",
        "--history",
        sc.to_str().unwrap(),
        plan.to_str().unwrap(),
    ]);
    assert!(run.expect(0).stdout.starts_with("valid history"));
}

/// Writes a broken copy of a generated scenario and expects both `solve` and `check` to refuse
/// it with exit 2, naming the error code and the field.
fn refused(edit: impl Fn(&mut Value), code: &str, path: &str) {
    let (dir, sc) = generated(&[]);
    let plan = dir.path().join("plan.json");
    round_trip(&sc, &plan, &[]);
    let mut v = read_json(&sc);
    edit(&mut v);
    write_json(&sc, &v);
    for args in [
        vec!["solve", sc.to_str().unwrap()],
        vec!["check", sc.to_str().unwrap(), plan.to_str().unwrap()],
    ] {
        let run = exec(&args).expect(2);
        assert!(run.stdout.is_empty(), "nothing is written: {}", run.stdout);
        let named = format!("[{code}] {path}: ");
        assert!(
            run.stderr.contains(&named),
            "`{named}` not in:\n{}",
            run.stderr
        );
        assert!(run.stderr.contains("hint: "), "{}", run.stderr);
        assert!(run.stderr.contains("is not a valid baton-scenario/1 file"));
    }
}

#[test]
fn a_missing_field_is_named() {
    refused(
        |v| {
            v["items"][3].as_object_mut().unwrap().remove("latest");
        },
        "missing_field",
        "items[3].latest",
    );
}

#[test]
fn an_unknown_node_is_named() {
    refused(
        |v| v["items"][0]["pickup"] = "31,0".into(),
        "unknown_node",
        "items[0].pickup",
    );
}

#[test]
fn an_inverted_window_is_named() {
    refused(
        |v| {
            let earliest = v["items"][2]["earliest"].as_f64().unwrap();
            v["items"][2]["latest"] = (earliest - 1.0).into();
        },
        "inverted_window",
        "items[2].latest",
    );
}

#[test]
fn a_zero_capacity_is_named() {
    refused(
        |v| v["robots"][1]["capacity"] = 0.into(),
        "invalid_value",
        "robots[1].capacity",
    );
}

#[test]
fn a_duplicate_id_is_named() {
    refused(
        |v| v["robots"][5]["id"] = v["robots"][2]["id"].clone(),
        "duplicate_id",
        "robots[5].id",
    );
}

#[test]
fn every_problem_of_a_file_is_listed() {
    refused(
        |v| {
            v["items"][0]["dropoff"] = "nowhere".into();
            v["robots"][0]["capacity"] = 0.into();
        },
        "unknown_node",
        "items[0].dropoff",
    );
    refused(
        |v| {
            v["items"][0]["dropoff"] = "nowhere".into();
            v["robots"][0]["capacity"] = 0.into();
        },
        "invalid_value",
        "robots[0].capacity",
    );
}

#[test]
fn text_that_is_not_json_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{ \"format\": \"baton-scenario/1\", robots: [").unwrap();
    let run = exec(&["solve", bad.to_str().unwrap()]).expect(2);
    assert!(run.stderr.contains("[not_json] (file): "), "{}", run.stderr);
    assert!(run.stderr.contains("line 1"), "{}", run.stderr);
    std::fs::write(&bad, [0xff, 0xfe, 0x00]).unwrap();
    let run = exec(&["solve", bad.to_str().unwrap()]).expect(2);
    assert!(run.stderr.contains("cannot read the scenario file"));
}

#[test]
fn nonexistent_files_are_named() {
    let (dir, sc) = generated(&[]);
    let missing = dir.path().join("missing.json");
    let run = exec(&["solve", missing.to_str().unwrap()]).expect(2);
    assert!(
        run.stderr.contains("cannot read the scenario file") && run.stderr.contains("missing.json"),
        "{}",
        run.stderr
    );
    let run = exec(&["check", sc.to_str().unwrap(), missing.to_str().unwrap()]).expect(2);
    assert!(
        run.stderr.contains("cannot read the plan file"),
        "{}",
        run.stderr
    );
    let run = exec(&["check", missing.to_str().unwrap(), sc.to_str().unwrap()]).expect(2);
    assert!(run.stderr.contains("cannot read the scenario file"));
    let nowhere = dir.path().join("no-such-dir/plan.json");
    let run = exec(&[
        "solve",
        sc.to_str().unwrap(),
        "--out",
        nowhere.to_str().unwrap(),
    ]);
    assert!(run.expect(2).stderr.contains("cannot write the plan"));
}

#[test]
fn a_plan_that_is_not_a_plan_file_exits_2() {
    let (dir, sc) = generated(&[]);
    // A scenario where the plan belongs: the wrong format.
    let run = exec(&["check", sc.to_str().unwrap(), sc.to_str().unwrap()]).expect(2);
    assert!(run.stderr.contains("is not a valid baton-plan/1 file"));
    assert!(
        run.stderr.contains("[wrong_format] format: "),
        "{}",
        run.stderr
    );
    let plan = dir.path().join("plan.json");
    round_trip(&sc, &plan, &[]);
    let mut v = read_json(&plan);
    v.as_object_mut().unwrap().remove("summary");
    v["robots"][0]["actions"][0]["time"] = "soon".into();
    write_json(&plan, &v);
    let run = exec(&["check", sc.to_str().unwrap(), plan.to_str().unwrap()]).expect(2);
    assert!(
        run.stderr.contains("[missing_field] summary: "),
        "{}",
        run.stderr
    );
    assert!(
        run.stderr.contains("robots[0].actions[0].time"),
        "{}",
        run.stderr
    );
}

/// The first robot with a deliver, and that deliver's index.
fn some_delivery(plan: &Value) -> (usize, usize) {
    let robots = plan["robots"].as_array().unwrap();
    robots
        .iter()
        .enumerate()
        .find_map(|(r, rp)| {
            let actions = rp["actions"].as_array().unwrap();
            let i = actions.iter().position(|a| a["kind"] == "deliver")?;
            Some((r, i))
        })
        .expect("some robot delivers")
}

#[test]
fn a_tampered_plan_is_invalid() {
    let (dir, sc) = generated(&[]);
    let plan = dir.path().join("plan.json");
    let good = round_trip(&sc, &plan, &[]);

    // A delivery moved earlier than the robot can get there.
    let (r, i) = some_delivery(&good);
    let mut v = good.clone();
    let t = v["robots"][r]["actions"][i]["time"].as_f64().unwrap();
    v["robots"][r]["actions"][i]["time"] = (t - 3.0).into();
    write_json(&plan, &v);
    let run = exec(&["check", sc.to_str().unwrap(), plan.to_str().unwrap()]).expect(1);
    assert!(run.stdout.starts_with("invalid plan: "), "{}", run.stdout);
    let robot = good["robots"][r]["id"].as_str().unwrap();
    let named = format!("robot {robot}, action {i} (deliver");
    assert!(
        run.stdout.contains(&named),
        "`{named}` not in\n{}",
        run.stdout
    );

    // A summary that claims less than the actions cost.
    let mut v = good.clone();
    let cost = v["summary"]["cost"].as_f64().unwrap();
    v["summary"]["cost"] = (cost - 1.0).into();
    write_json(&plan, &v);
    let run = exec(&["check", sc.to_str().unwrap(), plan.to_str().unwrap()]).expect(1);
    assert!(run.stdout.contains("[cost] "), "{}", run.stdout);
    assert!(
        close(printed(&run.stdout, "cost"), cost),
        "recomputed, not copied"
    );

    // A robot whose plan was dropped.
    let mut v = good;
    v["robots"].as_array_mut().unwrap().remove(r);
    write_json(&plan, &v);
    exec(&["check", sc.to_str().unwrap(), plan.to_str().unwrap()]).expect(1);
}

#[test]
fn bad_arguments_exit_2_and_help_exits_0() {
    let run = exec(&["generate", "grid"]).expect(2);
    assert!(run.stderr.contains("--items"), "{}", run.stderr);
    let run = exec(&["generate", "grid", "--items", "5", "--robots", "0"]).expect(2);
    assert!(run.stderr.contains("--robots"), "{}", run.stderr);
    let run = exec(&["generate", "grid", "--items", "5", "--chooser", "nearest"]).expect(2);
    assert!(run.stderr.contains("paper"), "{}", run.stderr);
    exec(&["fly"]).expect(2);
    exec::<&str>(&[]).expect(2);
    let help = exec(&["--help"]).expect(0);
    for cmd in ["generate", "solve", "check"] {
        assert!(help.stdout.contains(cmd), "{}", help.stdout);
    }
    let run = exec(&["check", "-", "-"]).expect(2);
    assert!(run.stderr.contains("standard input"), "{}", run.stderr);
}
