//! The simulator's half of the reader fuzz test (`crates/baton/tests/fuzz_readers.rs` has the
//! readers, planner and checker, and the shared mutator in `fuzz_support`): mutants of the
//! examples, Li & Lim and PDPT instances and the paper's grid are read, and every accepted one
//! is simulated as `baton simulate` does (default settings, stations cleared) and its history
//! checked by the independent checker. A scenario `baton simulate` refuses for its span
//! (`baton::format::bounds::too_long_to_simulate`) counts as refused by the simulation.
//!
//! No case may panic or take longer than 5 s, every accepted scenario must give a valid
//! history, every refusal must name a field. `BATON_FUZZ_SECONDS` (default 30) sets the run's
//! length; the longer run is `BATON_FUZZ_SECONDS=600 cargo test --release -p baton-sim --test
//! fuzz_simulate -- --include-ignored --nocapture` (the mutant test is ignored until the
//! failures it finds in the online planner and simulator are fixed).

#[path = "../../baton/tests/fuzz_support/mod.rs"]
mod fuzz_support;

use baton::check::check_history;
use baton::format::bounds::too_long_to_simulate;
use baton::format::{read_scenario, write_scenario};
use baton_sim::generate::{paper_grid, GridSpec};
use baton_sim::sim::{simulate, SimConfig};
use baton_sim::{lilim, pdpt};
use fuzz_support::{
    assert_no_failures, budget, check_refusal, repo_file, report, run_case, seed, Mutator, Tally,
    Verdict,
};
use std::time::Instant;

/// The valid scenarios the mutants start from.
fn seed_scenarios() -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = [
        "examples/tiny-grid.json",
        "examples/office.json",
        "examples/euclid-hard.json",
        "examples/cobot/cobot-a.json",
    ]
    .iter()
    .map(|p| (p.to_string(), repo_file(p)))
    .collect();
    for name in ["lc101", "lr201"] {
        let text = repo_file(&format!("bench/data/li-lim/pdp_100/{name}.txt"));
        let sc = lilim::import(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        out.push((format!("Li & Lim {name}"), write_scenario(&sc)));
    }
    for path in [
        "bench/data/pdpt/ghilas-2018-pdptw-t/Ghilas_A_R20-K8-T2.txt",
        "bench/data/pdpt/lyu-yu-2023/PDPT/PDPT-R10-K2-T1/PDPT-R10-K2-T1-Q100-0.txt",
    ] {
        let sc = pdpt::import(&repo_file(path)).unwrap_or_else(|e| panic!("{path}: {e}"));
        out.push((path.to_string(), write_scenario(&sc)));
    }
    let grid = paper_grid(&GridSpec::paper(20, 6), 18);
    out.push(("the paper's grid, 20 items".into(), write_scenario(&grid)));
    out
}

/// A mutated scenario: refused properly (by the reader, or by `baton simulate` for its span),
/// or simulated to a valid history.
fn simulate_case(text: String) -> Verdict {
    let mut sc = match read_scenario(&text) {
        Err(e) => {
            return match check_refusal(&e) {
                Ok(()) => Verdict::Refused,
                Err(why) => Verdict::Failed(why),
            }
        }
        Ok(sc) => sc,
    };
    let cfg = SimConfig::default();
    if too_long_to_simulate(&sc, cfg.report_interval.0).is_some() {
        return Verdict::RefusedLater;
    }
    // As `baton simulate` does: the online planner hands over simultaneously everywhere.
    sc.stations.clear();
    let out = simulate(&sc, &cfg);
    let r = check_history(&sc, &out.history);
    if out.timed_out || !r.is_valid() {
        let list: Vec<String> = r.violations.iter().map(|v| v.to_string()).collect();
        return Verdict::Failed(format!(
            "the history of an accepted scenario is invalid (timed out: {}):\n  {}",
            out.timed_out,
            list.join("\n  ")
        ));
    }
    Verdict::Accepted
}

/// Every seed simulates to a valid history as it is.
#[test]
fn every_seed_simulates() {
    for (name, text) in seed_scenarios() {
        match simulate_case(text) {
            Verdict::Accepted => {}
            Verdict::Failed(why) => panic!("{name}: {why}"),
            _ => panic!("{name}: refused"),
        }
    }
}

/// Ignored in CI until the online planner and the simulator are fixed: on today's code about
/// one accepted mutant in 40 gives an invalid history (see the report of issue 18, item 10:
/// the planner revising every tick without settling an item no robot can serve any more, and
/// the simulator's time limit not counting action durations). Run it with `-- --ignored`.
#[test]
#[ignore = "finds invalid histories in the online planner and simulator (issue 18, item 10)"]
fn mutants_simulate_to_valid_histories() {
    let seeds = seed_scenarios();
    let mut m = Mutator::new(seed() ^ 0x5151);
    let mut tally = Tally::default();
    let started = Instant::now();
    let budget = budget();
    while started.elapsed() < budget || tally.tried == 0 {
        let (name, text) = &seeds[m.pick(seeds.len())];
        let mutant = m.mutate(text);
        let t = mutant.text();
        run_case(
            &mut tally,
            &format!("simulate {name}"),
            &mutant,
            move || simulate_case(t),
        );
    }
    report("simulated scenarios", &tally, started.elapsed());
    assert_no_failures("simulated scenarios", &tally);
    if tally.tried >= 300 {
        assert!(tally.accepted > 0 && tally.refused > 0, "{tally:?}");
    }
}
