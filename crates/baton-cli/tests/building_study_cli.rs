//! `baton experiment building` end to end at tiny sizes: the table and the CSV have their
//! shape, every history is valid, and the must-show of issue 22: with zone-bound robots,
//! transfers deliver items that no plan without transfers can deliver.

use baton_sim::building_study::{CSV_HEADER, TABLE_COLUMNS};
use std::collections::HashMap;
use std::path::Path;

mod common;
use common::exec;

/// One CSV row by column name.
type Row = HashMap<String, String>;

fn rows(csv: &str) -> Vec<Row> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            header
                .iter()
                .map(|h| h.to_string())
                .zip(l.split(',').map(str::to_string))
                .collect()
        })
        .collect()
}

fn num(r: &Row, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k} = {}", r[k]))
}

/// Delivered items summed over the trials of one cell and arm.
fn delivered(rows: &[Row], site: &str, mix: &str, windows: &str, transfers: &str) -> f64 {
    let at: Vec<&Row> = rows
        .iter()
        .filter(|r| r["site"] == site && r["mix"] == mix && r["windows"] == windows)
        .filter(|r| r["transfers"] == transfers)
        .collect();
    assert!(!at.is_empty(), "no {site} {mix} {windows} {transfers}");
    at.iter().map(|r| num(r, "delivered")).sum()
}

#[test]
fn a_tiny_study_has_its_shape_every_history_valid_and_transfers_deliver_more() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let rmf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench/data/rmf/office_nav.yaml");
    let run = exec(&[
        "experiment",
        "building",
        "--trials",
        "2",
        "--floors",
        "2",
        "--robots",
        "4",
        "--items",
        "12",
        "--jobs",
        "2",
        "--rmf",
        rmf.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .expect(0);
    // 4 tower mixes and 3 office mixes (4 robots: one in four is one), × 2 window kinds.
    assert!(run.stdout.contains("every history valid"), "{}", run.stdout);
    let header = format!("| {} |", TABLE_COLUMNS.join(" | "));
    assert!(run.stdout.contains(&header), "{}", run.stdout);
    let table_rows = |site: &str| {
        run.stdout
            .lines()
            .filter(|l| l.starts_with(&format!("| {site} |")))
            .count()
    };
    assert_eq!((table_rows("tower"), table_rows("office")), (8, 6));
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains(&header));
    for f in ["building-delivered.svg", "building-cost.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }

    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some(CSV_HEADER));
    let rows = rows(&csv);
    assert_eq!(rows.len(), 14 * 2 * 2);
    for r in &rows {
        assert_eq!(r["valid"], "true", "{r:?}");
        assert_eq!(r["timed_out"], "false", "{r:?}");
        assert!(num(r, "delivered") <= num(r, "items"));
        assert!((0.0..=100.0).contains(&num(r, "delivered_pct")));
    }

    // The office with every robot bound to a wing: some items lie across the wings, no
    // robot alone can carry them, so no plan without transfers delivers them …
    for windows in ["hard", "soft"] {
        for r in rows
            .iter()
            .filter(|r| r["site"] == "office" && r["mix"] == "none" && r["windows"] == windows)
        {
            assert!(num(r, "need_handover") > 0.0, "{r:?}");
            if r["transfers"] == "off" {
                let servable = num(r, "items") - num(r, "need_handover");
                assert!(num(r, "delivered") <= servable, "{r:?}");
                assert_eq!(num(r, "transfers_made"), 0.0);
            }
        }
        // … and with transfers they are handed over at a shared node and delivered.
        let (with, without) = (
            delivered(&rows, "office", "none", windows, "on"),
            delivered(&rows, "office", "none", windows, "off"),
        );
        assert!(with > without, "office none {windows}: {with} vs {without}");
    }
    // The tower with one lift robot and the others bound to their floors, hard windows: the
    // lift robot cannot carry every cross-floor item in time alone; with hand-overs at the
    // lobbies more arrive.
    let (with, without) = (
        delivered(&rows, "tower", "one", "hard", "on"),
        delivered(&rows, "tower", "one", "hard", "off"),
    );
    assert!(with > without, "tower one hard: {with} vs {without}");
}

#[test]
fn a_missing_office_graph_or_one_floor_is_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let o = out.to_str().unwrap();
    let run = exec(&[
        "experiment",
        "building",
        "--rmf",
        "/nonexistent.yaml",
        "--out",
        o,
    ]);
    let run = run.expect(2);
    assert!(run.stderr.contains("--no-office"), "{}", run.stderr);
    let run = exec(&[
        "experiment",
        "building",
        "--floors",
        "1",
        "--no-office",
        "--out",
        o,
    ]);
    assert!(run.expect(2).stderr.contains("--floors"));
}
