//! `baton simulate` and `baton experiment fig6` end to end: the histories they produce pass the
//! checker, the files they write are there and well-formed, and bad input exits 2 naming the
//! problem (never a panic).

use serde_json::Value;
use std::path::{Path, PathBuf};
use tempfile::TempDir;

mod common;
use common::exec;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A small scenario of the paper's kind (requests released over time) in a fresh directory.
fn generated() -> (TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("scenario.json");
    exec(&[
        "generate",
        "grid",
        "--items",
        "30",
        "--robots",
        "8",
        "--seed",
        "3",
        "--out",
        s(&sc),
    ])
    .expect(0);
    (dir, sc)
}

/// The value of a `name value` summary line.
fn printed(text: &str, name: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with(name))
        .unwrap_or_else(|| panic!("no `{name}` line in:\n{text}"));
    line.trim_start()[name.len()..]
        .split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no number in `{line}`"))
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Simulates with `flags`, expects a valid history, checks it with `baton check --history`, and
/// returns the history file and what simulate printed.
fn simulated(sc: &Path, history: &Path, flags: &[&str]) -> (Value, String) {
    let mut args = vec!["simulate", s(sc), "--out", s(history)];
    args.extend_from_slice(flags);
    let run = exec(&args).expect(0);
    assert!(run.stdout.contains("history valid"), "{}", run.stdout);
    for name in [
        "cost",
        "distance",
        "lateness",
        "late items",
        "transfers",
        "delivered",
    ] {
        printed(&run.stdout, name);
    }
    for name in ["rejected", "lost", "cancelled", "latency", "wall time"] {
        assert!(run.stdout.contains(name), "no {name}:\n{}", run.stdout);
    }
    assert!(run.stdout.contains("p99"), "{}", run.stdout);
    assert!(
        run.stdout.contains("rounds,") && run.stdout.contains("bid parts computed"),
        "no auction counters:\n{}",
        run.stdout
    );
    let file = read_json(history);
    assert_eq!(file["format"], "baton-plan/1");
    let cost = file["summary"]["cost"].as_f64().unwrap();
    assert!((printed(&run.stdout, "cost") - cost).abs() <= 1e-6 * cost.max(1.0));
    let checked = exec(&["check", "--history", s(sc), s(history)]).expect(0);
    assert!(
        checked.stdout.starts_with("valid history"),
        "{}",
        checked.stdout
    );
    (file, run.stdout)
}

#[test]
fn a_simulated_history_passes_the_checker() {
    let (dir, sc) = generated();
    let (file, out) = simulated(&sc, &dir.path().join("h.json"), &[]);
    assert_eq!(file["summary"]["delivered"], 30);
    assert!(out.starts_with("simulated 30 requests with 8 robots, transfers on"));
    // The same seed replays the same run.
    let (again, _) = simulated(&sc, &dir.path().join("h2.json"), &[]);
    assert_eq!(file["summary"], again["summary"]);
}

#[test]
fn without_transfers_nothing_changes_hands() {
    let (dir, sc) = generated();
    let (file, out) = simulated(
        &sc,
        &dir.path().join("h.json"),
        &["--no-transfers", "--report-interval", "2", "--seed", "9"],
    );
    assert_eq!(file["summary"]["transfers"], 0);
    assert!(out.contains("transfers off"));
}

#[test]
fn faults_from_inline_json_and_from_a_file() {
    let (dir, sc) = generated();
    let spec = r#"{"deaths": [{"robot": "r2", "at": 10}],
                   "cancellations": [{"item": "m4", "at": 1}],
                   "delay": {"probability": 0.2, "min": 1, "max": 3}}"#;
    let (file, _) = simulated(
        &sc,
        &dir.path().join("h.json"),
        &["--faults", spec, "--seed", "5", "--dead-timeout", "4"],
    );
    let r2 = file["robots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["id"] == "r2")
        .unwrap();
    assert_eq!(r2["died_at"], 10.0);
    assert_eq!(file["cancelled"], serde_json::json!(["m4"]));

    let path = dir.path().join("faults.json");
    std::fs::write(&path, spec).unwrap();
    let (from_file, _) = simulated(
        &sc,
        &dir.path().join("h2.json"),
        &["--faults", s(&path), "--seed", "5", "--dead-timeout", "4"],
    );
    assert_eq!(file["summary"], from_file["summary"]);
}

#[test]
fn a_bad_fault_spec_exits_2_naming_the_problem() {
    let (dir, sc) = generated();
    let cases = [
        (
            r#"{"deaths": [{"robot": "r99", "at": 5}]}"#,
            "deaths[0].robot",
        ),
        (
            r#"{"cancellations": [{"item": "m1", "at": -3}]}"#,
            "cancellations[0].at",
        ),
        (
            r#"{"blocks": [{"from": "0,0", "to": "99,0", "at": 1}]}"#,
            "blocks[0].to",
        ),
        (
            r#"{"delay": {"probability": 2, "min": 1, "max": 3}}"#,
            "probability",
        ),
        (r#"{"deaths": 3}"#, "not a valid spec"),
        (r#"{"dead": []}"#, "unknown field `dead`"),
        ("no-such-faults.json", "neither inline JSON"),
    ];
    let out = dir.path().join("h.json");
    for (spec, named) in cases {
        let run = exec(&["simulate", s(&sc), "--faults", spec, "--out", s(&out)]).expect(2);
        assert!(
            run.stderr.contains("fault spec") && run.stderr.contains(named),
            "`{named}` not in:\n{}",
            run.stderr
        );
        assert!(run.stdout.is_empty(), "{}", run.stdout);
        assert!(!out.exists(), "no history is written for bad input");
    }
}

#[test]
fn bad_simulate_input_exits_2() {
    let (dir, sc) = generated();
    let missing = dir.path().join("missing.json");
    let run = exec(&["simulate", s(&missing)]).expect(2);
    assert!(
        run.stderr.contains("cannot read the scenario file"),
        "{}",
        run.stderr
    );
    std::fs::write(&missing, "{ not json").unwrap();
    let run = exec(&["simulate", s(&missing)]).expect(2);
    assert!(run.stderr.contains("[not_json]"), "{}", run.stderr);
    let run = exec(&["simulate", s(&sc), "--report-interval", "0"]).expect(2);
    assert!(run.stderr.contains("--report-interval"), "{}", run.stderr);
    let run = exec(&["simulate", s(&sc), "--dead-timeout", "soon"]).expect(2);
    assert!(run.stderr.contains("--dead-timeout"), "{}", run.stderr);
    let nowhere = dir.path().join("no-such-dir/h.json");
    let run = exec(&["simulate", s(&sc), "--out", s(&nowhere)]).expect(2);
    assert!(
        run.stderr.contains("cannot write the history"),
        "{}",
        run.stderr
    );
}

#[test]
fn a_small_fig6_writes_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig6");
    let run = exec(&[
        "experiment",
        "fig6",
        "--trials",
        "2",
        "--items",
        "10,20",
        "--robots",
        "10",
        "--jobs",
        "2",
        "--out",
        s(&out),
    ])
    .expect(0);
    assert!(run.stdout.contains("every history valid"), "{}", run.stdout);
    assert!(run.stdout.contains("| 10 |") && run.stdout.contains("| 20 |"));

    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 2 * 2 * 2, "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    for col in [
        "items",
        "trial",
        "seed",
        "transfers",
        "cost",
        "distance",
        "lateness",
        "late_items",
        "transfers_made",
        "delivered",
        "lower_bound",
        "planning_seconds_total",
        "latency_mean_us",
        "latency_p99_us",
        "latency_max_us",
        "valid",
    ] {
        assert!(header.contains(&col), "no column {col}: {}", lines[0]);
    }
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
    for row in &rows {
        assert_eq!(row.len(), header.len());
        assert_eq!(row[col("valid")], "true");
        assert_eq!(row[col("delivered")], row[col("items")]);
        let cost: f64 = row[col("cost")].parse().unwrap();
        let bound: f64 = row[col("lower_bound")].parse().unwrap();
        assert!(cost + 1e-6 >= bound, "{row:?}");
    }
    // Both arms of a trial share a seed.
    for pair in rows.chunks(2) {
        assert_eq!(pair[0][col("seed")], pair[1][col("seed")]);
        assert_eq!(
            (pair[0][col("transfers")], pair[1][col("transfers")]),
            ("on", "off")
        );
        assert_eq!(pair[1][col("transfers_made")], "0");
    }

    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("| items |") && md.contains("| 20 |"), "{md}");
    for name in ["fig6.png", "fig6.svg", "transfers.png", "transfers.svg"] {
        let len = std::fs::metadata(out.join(name)).map_or(0, |m| m.len());
        assert!(len > 1000, "{name} is {len} bytes");
    }
    let png = std::fs::read(out.join("fig6.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = std::fs::read_to_string(out.join("fig6.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("lower bound"));

    // The same seed gives the same numbers.
    let again = dir.path().join("again");
    exec(&[
        "experiment",
        "fig6",
        "--trials",
        "2",
        "--items",
        "10,20",
        "--robots",
        "10",
        "--jobs",
        "1",
        "--out",
        s(&again),
    ])
    .expect(0);
    let other = std::fs::read_to_string(again.join("results.csv")).unwrap();
    let costs = |text: &str| -> Vec<String> {
        text.lines()
            .map(|l| {
                l.split(',')
                    .take(col("cost") + 1)
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect()
    };
    assert_eq!(costs(&csv), costs(&other));
}

#[test]
fn bad_experiment_arguments_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    for (args, named) in [
        (vec!["--items", "10,0"], "--items"),
        (vec!["--items", "10,x"], "--items"),
        (vec!["--items", "10,10"], "twice"),
        (vec!["--trials", "0"], "--trials"),
        (vec!["--robots", "0"], "--robots"),
        (vec!["--jobs", "0"], "--jobs"),
    ] {
        let mut all = vec!["experiment", "fig6", "--out", s(&out)];
        all.extend(args);
        let run = exec(&all).expect(2);
        assert!(
            run.stderr.contains(named),
            "`{named}` not in:\n{}",
            run.stderr
        );
    }
    // The output directory cannot be created under a file.
    let file = dir.path().join("file");
    std::fs::write(&file, "x").unwrap();
    let run = exec(&[
        "experiment",
        "fig6",
        "--trials",
        "1",
        "--items",
        "4",
        "--robots",
        "2",
        "--out",
        s(&file.join("sub")),
    ])
    .expect(2);
    assert!(
        run.stderr.contains("cannot create the output directory"),
        "{}",
        run.stderr
    );
    exec(&["experiment"]).expect(2);
    exec(&["experiment", "fig7"]).expect(2);
    let help = exec(&["--help"]).expect(0);
    assert!(help.stdout.contains("simulate") && help.stdout.contains("experiment"));
}

#[test]
fn an_admission_limit_rejects_requests_while_the_backlog_is_full() {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("few.json");
    // Two robots, forty requests: far more waiting than one per robot.
    let gen = [
        "generate", "grid", "--items", "40", "--robots", "2", "--seed", "3", "--out",
    ];
    exec(&[&gen[..], &[s(&sc)]].concat()).expect(0);
    let (free, _) = simulated(&sc, &dir.path().join("free.json"), &[]);
    let (limited, out) = simulated(
        &sc,
        &dir.path().join("limited.json"),
        &["--max-waiting", "1"],
    );
    let rejected = |f: &Value| f["rejected"].as_array().map_or(0, Vec::len);
    assert_eq!(rejected(&free), 0, "no limit, soft windows: all accepted");
    assert!(rejected(&limited) > 0, "{out}");
    let delivered = limited["summary"]["delivered"].as_u64().unwrap() as usize;
    assert_eq!(delivered + rejected(&limited), 40, "{out}");
    let zero = exec(&["simulate", s(&sc), "--max-waiting", "0"]).expect(2);
    assert!(zero.stderr.contains("--max-waiting"), "{}", zero.stderr);
}
