//! Unit tests of the experiment: pairing, CSV, seeds, order and validity of small runs.

use super::*;
use crate::generate::WindowReading;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9 * a.abs().max(b.abs()).max(1.0)
}

fn result(items: usize, trial: usize, transfers: bool, cost: f64) -> RunResult {
    RunResult {
        spec: RunSpec {
            items,
            trial,
            seed: trial_seed(1, items, trial),
            transfers,
            mode: Mode::Online,
            reading: WindowReading::PickupAndDelivery,
        },
        cost,
        distance: cost - 4.0,
        lateness: 0.0,
        late_items: 0,
        transfers_made: if transfers { trial + 1 } else { 0 },
        delivered: items,
        lower_bound: 50.0,
        planning_seconds: 0.003,
        latencies_us: vec![1000.0, 2000.0],
        improve_iterations: 0,
        valid: true,
        violations: 0,
        timed_out: false,
    }
}

#[test]
fn the_ratio_is_paired_per_trial() {
    // Trial 0 halves the cost, trial 1 keeps it: a ratio of means would give 0.6.
    let rs = vec![
        result(10, 0, true, 100.0),
        result(10, 0, false, 200.0),
        result(10, 1, true, 50.0),
        result(10, 1, false, 50.0),
    ];
    let s = &summarize(&rs)[0];
    assert_eq!(s.items, 10);
    assert!(close(s.ratio.mean, 0.75));
    assert!(close(s.ratio.std, (0.125f64).sqrt()));
    assert!(close(s.ratio.ci95, 1.96 * 0.125f64.sqrt() / 2f64.sqrt()));
    assert!(close(s.cost_with.mean, 75.0));
    assert!(close(s.cost_without.mean, 125.0));
    assert!(close(s.transfers.mean, 1.5));
    assert!(close(s.bound_with.mean, 1.5));
    assert!(close(s.lower_bound.mean, 50.0));
    assert_eq!(s.lower_bound.n, 2);
    assert!(close(s.latency_with.mean_us, 1500.0));
    assert!(close(s.latency_with.p99_us, 2000.0));
    assert_eq!((s.invalid, s.timed_out), (0, 0));
    let text = table(&summarize(&rs));
    assert!(text.contains("| 10 | 75.0 ± 35.4 | 125.0 ± 106.1 | 0.750 ± 0.490 |"));
    assert!(text.contains("1.5 ms, 2.0 ms"));
    assert!(!text.contains("invalid history"));
}

#[test]
fn csv_rows_follow_the_header() {
    let r = result(20, 3, true, 123.5);
    assert_eq!(
        csv_row(&r),
        format!(
            "20,3,{},on,123.5,119.5,0,0,4,20,50,0.003,1500,2000,2000,true,false,0,online,\
             pickup-and-delivery",
            r.spec.seed
        )
    );
    let text = csv(&[r.clone(), result(20, 3, false, 130.0)]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[0], CSV_HEADER);
    let columns = CSV_HEADER.split(',').count();
    assert_eq!(columns, 20);
    assert!(lines.iter().all(|l| l.split(',').count() == columns));
    assert!(lines[2].contains(",off,130,"));
}

#[test]
fn both_arms_share_a_seed_and_seeds_differ_across_trials() {
    let exp = Fig6 {
        sizes: vec![10, 20],
        trials: 3,
        ..Fig6::paper()
    };
    let runs = exp.runs();
    assert_eq!(runs.len(), 12);
    for pair in runs.chunks(2) {
        assert_eq!(pair[0].seed, pair[1].seed);
        assert!(pair[0].transfers && !pair[1].transfers);
    }
    let mut seeds: Vec<u64> = runs.iter().map(|r| r.seed).collect();
    seeds.dedup();
    assert_eq!(seeds.len(), 6);
    assert_eq!(Fig6::paper().sizes.last(), Some(&240));
}

#[test]
fn runs_in_sequence_give_the_same_results_as_runs_in_parallel() {
    let exp = Fig6 {
        sizes: vec![12],
        trials: 2,
        robots: 6,
        ..Fig6::paper()
    };
    let (par, _) = run_all(&exp, 2, &|_| {}).unwrap();
    let seq_exp = Fig6 {
        sequential: true,
        ..exp.clone()
    };
    let (seq, _) = run_all(&seq_exp, 2, &|_| {}).unwrap();
    let key = |r: &RunResult| (r.spec, r.cost, r.transfers_made, r.delivered, r.valid);
    assert_eq!(par.len(), 4);
    assert_eq!(
        par.iter().map(key).collect::<Vec<_>>(),
        seq.iter().map(key).collect::<Vec<_>>()
    );
}

#[test]
fn small_runs_are_valid_and_come_back_in_order() {
    let exp = Fig6 {
        sizes: vec![6, 4],
        trials: 2,
        robots: 4,
        ..Fig6::paper()
    };
    let count = std::sync::atomic::AtomicUsize::new(0);
    let (results, wall) = run_all(&exp, 2, &|_| {
        count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(count.into_inner(), 8);
    assert!(wall >= 0.0);
    let specs: Vec<RunSpec> = results.iter().map(|r| r.spec).collect();
    assert_eq!(specs, exp.runs());
    for r in &results {
        assert!(r.valid && !r.timed_out, "{r:?}");
        assert_eq!(r.delivered, r.spec.items);
        assert_eq!(r.latencies_us.len(), r.spec.items);
        assert!(r.cost + 1e-9 >= r.lower_bound, "{r:?}");
        if !r.spec.transfers {
            assert_eq!(r.transfers_made, 0);
        }
    }
    let sums = summarize(&results);
    assert_eq!(sums.iter().map(|s| s.items).collect::<Vec<_>>(), [6, 4]);
}

fn with_mode(mut r: RunResult, mode: Mode) -> RunResult {
    r.spec.mode = mode;
    r
}

#[test]
fn offline_ratios_pair_the_right_arms() {
    // One trial: online with 95, without 100; offline with 80, without 160; improved 90.
    let rs = vec![
        result(10, 0, true, 95.0),
        result(10, 0, false, 100.0),
        with_mode(result(10, 0, true, 80.0), Mode::Offline),
        with_mode(result(10, 0, false, 160.0), Mode::Offline),
        with_mode(result(10, 0, false, 90.0), Mode::Improved),
    ];
    let s = &summarize(&rs)[0];
    assert!(close(s.ratio.mean, 0.95));
    let o = s.offline.as_ref().expect("offline arms");
    assert!(close(o.with_vs_without.mean, 0.5));
    assert!(close(o.without_vs_online.mean, 1.6));
    assert!(close(o.with_vs_improved_without.unwrap().mean, 80.0 / 90.0));
    assert!(close(
        o.online_with_vs_improved_without.unwrap().mean,
        95.0 / 90.0
    ));
    assert!(close(o.improved_without.unwrap().cost.mean, 90.0));
    let text = offline_table(&summarize(&rs));
    assert!(text.contains(
        "| 10 | 50.0 | 95.0 (1.900) | 100.0 (2.000) | 80.0 (1.600) | 160.0 (3.200) | 90.0 (1.800) |"
    ));
    assert!(text.contains("| 10 | 0.500 ± 0.000 | 1.600 ± 0.000 | 0.889 ± 0.000 |"));
    // Without offline arms there is no offline table, and no improved ratios without those.
    assert!(offline_table(&summarize(&rs[..2])).is_empty());
    let o = summarize(&rs[..4])[0].offline.clone().unwrap();
    assert_eq!(o.with_vs_improved_without, None);
    assert_eq!(o.improved_without, None);
}

#[test]
fn modes_follow_the_switches() {
    let mut exp = Fig6 {
        sizes: vec![4],
        trials: 1,
        ..Fig6::paper()
    };
    assert_eq!(exp.modes(), [Mode::Online]);
    exp.improve = Some(Budget::Iterations(5));
    assert_eq!(exp.modes(), [Mode::Online], "improve needs offline");
    exp.offline = true;
    assert_eq!(exp.modes(), [Mode::Online, Mode::Offline, Mode::Improved]);
    let runs = exp.runs();
    let arms: Vec<(Mode, bool)> = runs.iter().map(|r| (r.mode, r.transfers)).collect();
    assert_eq!(
        arms,
        [
            (Mode::Online, true),
            (Mode::Online, false),
            (Mode::Offline, true),
            (Mode::Offline, false),
            (Mode::Improved, false)
        ]
    );
    assert!(runs.iter().all(|r| r.seed == runs[0].seed));
}

#[test]
fn offline_runs_are_valid_and_improving_never_costs_more() {
    for reading in [WindowReading::PickupAndDelivery, WindowReading::Delivery] {
        let exp = Fig6 {
            sizes: vec![8],
            trials: 2,
            robots: 4,
            reading,
            offline: true,
            improve: Some(Budget::Iterations(30)),
            ..Fig6::paper()
        };
        let (results, _) = run_all(&exp, 2, &|_| {}).unwrap();
        let specs: Vec<RunSpec> = results.iter().map(|r| r.spec).collect();
        assert_eq!(specs, exp.runs());
        for r in &results {
            assert!(r.valid && !r.timed_out, "{r:?}");
            assert_eq!(r.delivered, 8);
            assert!(r.cost + 1e-9 >= r.lower_bound, "{r:?}");
            assert_eq!(r.spec.reading, reading);
            assert!(r.spec.transfers || r.transfers_made == 0);
            assert_eq!(r.improve_iterations > 0, r.spec.mode == Mode::Improved);
        }
        for trial in results.chunks(5) {
            // Online with, without; offline with, without; improved without.
            assert!(trial[4].cost <= trial[3].cost + 1e-9);
        }
        // The shared auction of run_all gives what run_one gives alone.
        let alone = run_one(results[4].spec, &exp);
        assert_eq!(
            (alone.cost, alone.valid),
            (results[4].cost, results[4].valid)
        );
    }
}
