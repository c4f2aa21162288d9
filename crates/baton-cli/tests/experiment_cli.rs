//! `--window`, `--offline` and `--improve` end to end: `baton generate grid` writes the reading
//! asked for, a tiny `baton experiment fig6` of each mode has every history and plan valid and
//! every cost at or above the lower bound, and bad values exit 2 naming the flag.

use serde_json::Value;
use std::path::Path;

mod common;
use common::exec;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn generate_writes_the_window_reading_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let items = |window: &str| -> Vec<Value> {
        let out = dir.path().join(format!("{window}.json"));
        let mut args = vec![
            "generate", "grid", "--items", "40", "--robots", "4", "--seed", "9",
        ];
        if !window.is_empty() {
            args.extend(["--window", window]);
        }
        args.extend(["--out", s(&out)]);
        exec(&args).expect(0);
        let file: Value = serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
        file["items"].as_array().unwrap().clone()
    };
    let (default, trip, delivery) = (items(""), items("pickup-and-delivery"), items("delivery"));
    assert_eq!(default, trip, "the whole trip is the default reading");
    let num = |v: &Value, k: &str| v[k].as_f64().unwrap_or(0.0);
    let mut earlier = 0;
    for (t, d) in trip.iter().zip(&delivery) {
        assert_eq!((&t["pickup"], &t["dropoff"]), (&d["pickup"], &d["dropoff"]));
        assert_eq!(num(t, "latest"), num(d, "latest"));
        assert!(t.get("dropoff_earliest").is_none_or(Value::is_null));
        // Delivery reading: picked up from the release, delivered from m_S on.
        assert_eq!(num(d, "dropoff_earliest"), num(t, "earliest"));
        assert_eq!(num(d, "earliest"), num(d, "release"));
        earlier += usize::from(num(d, "earliest") < num(t, "earliest"));
    }
    assert!(
        earlier > 30,
        "most items may be picked up earlier: {earlier}"
    );
    let run = exec(&["generate", "grid", "--items", "4", "--window", "pickup"]).expect(2);
    assert!(run.stderr.contains("--window"), "{}", run.stderr);
    let help = exec(&["generate", "grid", "--help"]).expect(0);
    assert!(help.stdout.contains("ten minutes"), "{}", help.stdout);
}

/// Runs a tiny fig6 with `flags`, expects exit 0, and returns the CSV rows as column → value.
fn fig6(out: &Path, flags: &[&str]) -> Vec<std::collections::HashMap<String, String>> {
    let mut args = vec![
        "experiment",
        "fig6",
        "--trials",
        "2",
        "--items",
        "6,10",
        "--robots",
        "5",
        "--jobs",
        "2",
        "--out",
        s(out),
    ];
    args.extend_from_slice(flags);
    let run = exec(&args).expect(0);
    assert!(run.stdout.contains("valid."), "{}", run.stdout);
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            header
                .iter()
                .zip(l.split(','))
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

#[test]
fn every_mode_of_fig6_is_valid_and_above_the_bound() {
    let dir = tempfile::tempdir().unwrap();
    for (window, flags, modes) in [
        ("pickup-and-delivery", vec![], vec!["online"]),
        ("delivery", vec![], vec!["online"]),
        (
            "delivery",
            vec!["--offline", "--improve-iterations", "10"],
            vec!["online", "offline", "offline-improved"],
        ),
        (
            "pickup-and-delivery",
            vec!["--offline"],
            vec!["online", "offline"],
        ),
    ] {
        let out = dir.path().join(format!("{window}-{}", flags.len()));
        let mut all = vec!["--window", window];
        all.extend(flags.iter().copied());
        let rows = fig6(&out, &all);
        // 2 sizes × 2 trials × (2 arms per mode, 1 for the improved baseline).
        let per_trial = 2 * modes.len() - usize::from(modes.len() == 3);
        assert_eq!(rows.len(), 2 * 2 * per_trial, "{window} {flags:?}");
        for r in &rows {
            assert_eq!(r["valid"], "true", "{r:?}");
            assert_eq!(r["window"], window);
            assert!(modes.contains(&r["mode"].as_str()), "{r:?}");
            assert_eq!(r["delivered"], r["items"]);
            let cost: f64 = r["cost"].parse().unwrap();
            let bound: f64 = r["lower_bound"].parse().unwrap();
            assert!(cost + 1e-6 >= bound, "{r:?}");
            if r["mode"] == "offline-improved" {
                assert_eq!(
                    (r["transfers"].as_str(), r["improve_iterations"].as_str()),
                    ("off", "10")
                );
            }
        }
        let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
        assert!(md.contains(&format!("window: {window}")), "{md}");
        assert_eq!(md.contains("## Offline"), modes.len() > 1, "{md}");
        for name in ["offline.svg", "ratios.svg"] {
            assert_eq!(out.join(name).exists(), modes.len() > 1, "{name}");
        }
    }
}

#[test]
fn bad_offline_arguments_exit_2_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    for (args, named) in [
        (vec!["--improve", "5"], "--offline"),
        (vec!["--improve-iterations", "5"], "--offline"),
        (vec!["--offline", "--improve=-1"], "--improve"),
        (vec!["--offline", "--improve", "nan"], "--improve"),
        (
            vec!["--offline", "--improve", "1", "--improve-iterations", "3"],
            "--improve",
        ),
        (vec!["--window", "trip"], "--window"),
    ] {
        let mut all = vec![
            "experiment",
            "fig6",
            "--items",
            "4",
            "--trials",
            "1",
            "--out",
            s(&out),
        ];
        all.extend(args);
        let run = exec(&all).expect(2);
        assert!(
            run.stderr.contains(named),
            "`{named}` not in:\n{}",
            run.stderr
        );
    }
}

#[test]
fn a_tiny_scale_experiment_writes_its_table_csv_and_figures_with_every_history_valid() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("scale");
    let run = exec(&[
        "experiment",
        "scale",
        "--robots",
        "3,6",
        "--items-per-robot",
        "2",
        "--seeds",
        "1,2",
        "--out",
        s(&out),
    ])
    .expect(0);
    assert!(run.stdout.contains("every history valid"), "{}", run.stdout);
    // The table: a header, a rule and one row per map and fleet size.
    let rows: Vec<&str> = run.stdout.lines().filter(|l| l.starts_with('|')).collect();
    assert_eq!(rows.len(), 2 + 2 * 2, "{}", run.stdout);
    assert!(rows[0].contains("with transfers") && rows[0].contains("without"));
    for (row, grid) in rows[2..].iter().zip(["6×6", "8×8", "30×30", "30×30"]) {
        assert!(row.contains(grid) && row.ends_with("| valid |"), "{row}");
    }
    // The CSV: one row per map, size, seed and arm, every history checker-valid.
    let csv = std::fs::read_to_string(out.join("scale.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let body: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(body.len(), 2 * 2 * 2 * 2);
    for r in &body {
        assert_eq!(r.len(), header.len());
        assert_eq!(r[col("valid")], "true", "{r:?}");
        assert_eq!(r[col("timed_out")], "false", "{r:?}");
        let robots: usize = r[col("robots")].parse().unwrap();
        assert_eq!(r[col("items")].parse::<usize>().unwrap(), 2 * robots);
        assert_eq!(r[col("requests")], r[col("items")]);
        let (mean, p99): (f64, f64) = (
            r[col("latency_mean_us")].parse().unwrap(),
            r[col("latency_p99_us")].parse().unwrap(),
        );
        assert!(mean > 0.0 && p99 > 0.0, "{r:?}");
    }
    assert!(out.join("scale.svg").exists() && out.join("scale.md").exists());
    // Bad values exit 2 naming the flag; a size listed twice is refused.
    let bad = exec(&["experiment", "scale", "--robots", "0"]).expect(2);
    assert!(bad.stderr.contains("--robots"), "{}", bad.stderr);
    let bad = exec(&["experiment", "scale", "--maps", "round"]).expect(2);
    assert!(bad.stderr.contains("--maps"), "{}", bad.stderr);
    let twice = exec(&["experiment", "scale", "--robots", "3,3", "--out", s(&out)]).expect(2);
    assert!(twice.stderr.contains("twice"), "{}", twice.stderr);
}
