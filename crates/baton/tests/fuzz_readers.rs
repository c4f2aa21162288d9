//! A mutation fuzz test of the scenario and plan readers, the offline planner and the checker.
//!
//! Mutants of the valid example scenarios (and of the plans the library writes for them) are
//! read; every refusal must be a `FormatError` naming a field, every accepted scenario must
//! plan (offline auction, no improvement) to a plan the independent checker finds valid, and
//! every accepted plan must check without panicking. No case may panic or take longer than
//! `fuzz_support::CASE_LIMIT` (5 s).
//!
//! It runs for `BATON_FUZZ_SECONDS` (default 30, what CI runs); the longer run is
//! `BATON_FUZZ_SECONDS=600 cargo test --release -p baton --test fuzz_readers -- --nocapture`
//! (docs/formats.md). `BATON_FUZZ_SEED` picks another sequence of mutants. The simulator's half
//! is `crates/baton-sim/tests/fuzz_simulate.rs`.

mod fuzz_support;

use baton::auction::{solve, AuctionOptions};
use baton::check::check;
use baton::format::{plan_file, read_plan, read_scenario, write_plan, write_scenario};
use baton::model::Scenario;
use fuzz_support::{
    assert_no_failures, budget, check_refusal, max_cases, repo_file, report, run_case, seed,
    Mutator, Tally, Verdict,
};
use serde_json::{json, Value};
use std::sync::Arc;
use std::time::Instant;

/// The valid scenarios the mutants start from: every example, the office map with its fleet
/// (as the server reads them), and the library's own test data.
fn seed_scenarios() -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = [
        "examples/tiny-grid.json",
        "examples/office.json",
        "examples/euclid-hard.json",
        "examples/cobot/cobot-a.json",
        "examples/cobot/cobot-b.json",
        "crates/baton/tests/data/graph-cache-on-off.json",
        "crates/baton/tests/data/hopeless-holder-changes.json",
    ]
    .iter()
    .map(|p| (p.to_string(), repo_file(p)))
    .collect();
    let map: Value = serde_json::from_str(&repo_file("examples/office-map.json")).unwrap();
    let fleet: Value = serde_json::from_str(&repo_file("examples/office-fleet.json")).unwrap();
    let office = json!({
        "format": "baton-scenario/1",
        "map": map,
        "params": fleet["params"],
        "robots": fleet["robots"],
        "items": [
            { "id": "i1", "pickup": "cs0", "dropoff": "cn3", "earliest": 0, "latest": 200 },
            { "id": "i2", "pickup": "cn1", "dropoff": "cs5", "earliest": 10, "latest": 300, "release": 5 }
        ]
    });
    out.push(("office map + fleet".into(), office.to_string()));
    out
}

/// Every seed must read as it is: the bounds refuse nothing real.
#[test]
fn every_seed_reads_and_plans() {
    for (name, text) in seed_scenarios() {
        let sc = read_scenario(&text).unwrap_or_else(|e| panic!("{name}:\n{e}"));
        let plan = plan_file(&sc, &solve(&sc, AuctionOptions::default()).0);
        let r = check(&sc, &plan);
        assert!(r.is_valid(), "{name}: {:?}", r.violations);
        read_plan(&write_plan(&plan)).unwrap_or_else(|e| panic!("{name}'s plan:\n{e}"));
    }
}

/// A mutated scenario: refused properly, or planned to a valid plan.
fn scenario_case(text: String) -> Verdict {
    let sc = match read_scenario(&text) {
        Err(e) => {
            return match check_refusal(&e) {
                Ok(()) => Verdict::Refused,
                Err(why) => Verdict::Failed(why),
            }
        }
        Ok(sc) => sc,
    };
    if let Err(e) = read_scenario(&write_scenario(&sc)) {
        return Verdict::Failed(format!(
            "the accepted scenario, written back, is refused:\n{e}"
        ));
    }
    let (sched, _) = solve(&sc, AuctionOptions::default());
    let plan = plan_file(&sc, &sched);
    let r = check(&sc, &plan);
    if !r.is_valid() {
        let list: Vec<String> = r.violations.iter().map(|v| v.to_string()).collect();
        return Verdict::Failed(format!(
            "the plan of an accepted scenario is invalid:\n  {}",
            list.join("\n  ")
        ));
    }
    if let Err(e) = read_plan(&write_plan(&plan)) {
        return Verdict::Failed(format!("the planner's own plan is refused:\n{e}"));
    }
    Verdict::Accepted
}

/// A mutated plan: refused properly, or checked (valid or not) without trouble, and written
/// back it reads again.
fn plan_case(sc: Arc<Scenario>, text: String) -> Verdict {
    let plan = match read_plan(&text) {
        Err(e) => {
            return match check_refusal(&e) {
                Ok(()) => Verdict::Refused,
                Err(why) => Verdict::Failed(why),
            }
        }
        Ok(p) => p,
    };
    let _ = check(&sc, &plan);
    if let Err(e) = read_plan(&write_plan(&plan)) {
        return Verdict::Failed(format!("an accepted plan, written back, is refused:\n{e}"));
    }
    Verdict::Accepted
}

#[test]
fn mutants_of_scenarios_and_plans() {
    let seeds = seed_scenarios();
    // The plans the library writes for the seeds, each with its scenario.
    let plans: Vec<(Arc<Scenario>, String)> = seeds
        .iter()
        .map(|(_, text)| {
            let sc = read_scenario(text).expect("seeds read (see every_seed_reads_and_plans)");
            let plan = write_plan(&plan_file(&sc, &solve(&sc, AuctionOptions::default()).0));
            (Arc::new(sc), plan)
        })
        .collect();
    let mut m = Mutator::new(seed());
    let (mut scenarios, mut plan_files) = (Tally::default(), Tally::default());
    let started = Instant::now();
    let budget = budget();
    let most = max_cases().unwrap_or(u64::MAX);
    let mut cases = 0u64;
    while (started.elapsed() < budget && cases < most) || scenarios.tried == 0 {
        cases += 1;
        if m.pick(4) > 0 {
            let (name, text) = &seeds[m.pick(seeds.len())];
            let mutant = m.mutate(text);
            let t = mutant.text();
            run_case(
                &mut scenarios,
                &format!("scenario {name}"),
                &mutant,
                move || scenario_case(t),
            );
        } else {
            let (sc, text) = &plans[m.pick(plans.len())];
            let mutant = m.mutate(text);
            let (sc, t) = (Arc::clone(sc), mutant.text());
            run_case(&mut plan_files, "plan", &mutant, move || plan_case(sc, t));
        }
    }
    let took = started.elapsed();
    report("scenario files", &scenarios, took);
    report("plan files", &plan_files, took);
    assert_no_failures("scenario files", &scenarios);
    assert_no_failures("plan files", &plan_files);
    if scenarios.tried >= 1000 {
        // A fuzzer that only ever refuses (or accepts) would test half of what it claims.
        assert!(
            scenarios.refused > 0 && scenarios.accepted > 0,
            "{scenarios:?}"
        );
    }
}
