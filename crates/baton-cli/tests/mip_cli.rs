//! `baton mip` and `baton example` end to end: plans written and re-checked by `baton check`,
//! the examples' verdicts in their exit codes, and bad arguments refused with the field named.
#![cfg(feature = "mip")]

mod common;

use common::exec;
use std::path::PathBuf;

fn example(name: &str) -> String {
    let p: PathBuf = [env!("CARGO_MANIFEST_DIR"), "..", "..", "examples", name]
        .iter()
        .collect();
    p.to_string_lossy().into_owned()
}

#[test]
fn an_offline_mip_plan_passes_baton_check() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plan = dir.path().join("plan.json");
    let plan = plan.to_string_lossy();
    let sc = example("office.json");
    let run = exec(&["mip", &sc, "--out", &plan, "--compare"]).expect(0);
    assert!(
        run.stderr.contains("status       optimal"),
        "{}",
        run.stderr
    );
    assert!(run.stderr.contains("auction, transfers"), "{}", run.stderr);
    exec(&["check", &sc, &plan]).expect(0);
}

#[test]
fn an_online_mip_history_passes_baton_check() {
    let dir = tempfile::tempdir().expect("tempdir");
    let hist = dir.path().join("history.json");
    let hist = hist.to_string_lossy();
    let sc = example("cobot/cobot-a.json");
    let run = exec(&["mip", &sc, "--online", "--out", &hist]).expect(0);
    assert!(
        run.stderr.contains("4 re-solves, 4 optimal"),
        "{}",
        run.stderr
    );
    exec(&["check", "--history", &sc, &hist]).expect(0);
}

#[test]
fn the_examples_succeed_and_draw_their_timelines() {
    let dir = tempfile::tempdir().expect("tempdir");
    for name in ["cobot-a", "cobot-b"] {
        let svg = dir.path().join(format!("{name}.svg"));
        let run = exec(&["example", name, "--svg", &svg.to_string_lossy()]).expect(0);
        assert!(run.stdout.contains("valid"), "{}", run.stdout);
        let doc = std::fs::read_to_string(&svg).expect("svg written");
        assert!(doc.starts_with("<svg") && doc.contains("cobot-1"));
    }
}

#[test]
fn a_bad_time_limit_is_refused_with_the_option_named() {
    let sc = example("office.json");
    let run = exec(&["mip", &sc, "--time-limit=-3"]).expect(2);
    assert!(run.stderr.contains("--time-limit"), "{}", run.stderr);
    let run = exec(&["mip", "no-such-file.json"]).expect(2);
    assert!(run.stderr.contains("no-such-file.json"), "{}", run.stderr);
}

/// A limit far too short for a 53-item Li & Lim instance: whether HiGHS returns in time or the
/// command answers without it (its presolve does not check the limit), the answer is a plan
/// stopped by the time limit that `baton check` accepts, and the solve's own report says so.
#[test]
fn a_short_time_limit_still_answers_with_a_valid_plan() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = lr101_in(dir.path());
    let plan = dir.path().join("plan.json");
    let plan = plan.to_string_lossy();
    let run = exec(&["mip", &sc, "--time-limit", "0.3", "--out", &plan]).expect(0);
    assert!(
        run.stderr.contains("status       time limit"),
        "{}",
        run.stderr
    );
    assert!(run.stderr.contains("checker: valid"), "{}", run.stderr);
    exec(&["check", &sc, &plan]).expect(0);
}

/// Online, the limit holds per request: each solve that HiGHS had not finished by the limit
/// leaves its request to the auction (and so does every request while such a solve still
/// runs), so on lr101 with a limit far below what the model needs the run still serves every
/// item, the executed history passes the checker, and the solves line accounts for every
/// request: re-solved, or left to the auction past the limit. (How many of each depends on the
/// machine; `held`'s unit tests pin the mechanism down.)
#[test]
fn online_a_short_time_limit_leaves_requests_to_the_auction_and_serves_all() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = lr101_in(dir.path());
    let hist = dir.path().join("history.json");
    let hist = hist.to_string_lossy();
    let run = exec(&[
        "mip",
        &sc,
        "--online",
        "--time-limit",
        "0.3",
        "--out",
        &hist,
    ])
    .expect(0);
    assert!(run.stderr.contains("delivered    53"), "{}", run.stderr);
    assert!(run.stderr.contains("checker: valid"), "{}", run.stderr);
    let line = run
        .stderr
        .lines()
        .find(|l| l.contains("re-solves"))
        .unwrap_or_else(|| panic!("no solves line in {}", run.stderr));
    let count = |after: &str| -> usize {
        line.split("; ")
            .find(|part| part.contains(after))
            .and_then(|part| part.split_whitespace().find_map(|w| w.parse().ok()))
            .unwrap_or(0)
    };
    let solved = count("re-solves");
    let past = count("past the time limit");
    assert_eq!(solved + past, 53, "every request accounted for: {line}");
    assert!(line.contains("slowest request"), "{line}");
}

/// Li & Lim lr101 imported as a scenario into `dir`; its path.
fn lr101_in(dir: &std::path::Path) -> String {
    let lr101: PathBuf = [
        env!("CARGO_MANIFEST_DIR"),
        "..",
        "..",
        "bench/data/li-lim/pdp_100/lr101.txt",
    ]
    .iter()
    .collect();
    let sc = dir.join("lr101.json").to_string_lossy().into_owned();
    exec(&["import", "lilim", &lr101.to_string_lossy(), "-o", &sc]).expect(0);
    sc
}
