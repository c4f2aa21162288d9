//! Public benchmark instances (`bench/data/`): the readers build scenarios that say what the
//! files say, the planner serves Li & Lim instances within their hard windows with at most K
//! robots and checker-valid plans, PDPT instances plan with and without transfers, and malformed
//! files are refused with the line of every problem.

use baton::check::check;
use baton::format::{plan_file, read_scenario, write_scenario, ActionKindWire, PlanFile};
use baton::model::Scenario;
use baton_sim::bench::{code, read_best_known, read_published, run, run_lilim, ImportError};
use baton_sim::{lilim, pdpt};
use std::path::PathBuf;

fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../bench/data")
        .join(rel)
}

fn text(rel: &str) -> String {
    std::fs::read_to_string(data(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn lilim_file(name: &str) -> String {
    text(&format!("li-lim/pdp_100/{name}.txt"))
}

fn pdptwt_file(name: &str) -> String {
    let group = if name.contains("-5T-") {
        "3R4K5T"
    } else {
        "3R4K4T"
    };
    text(&format!("pdpt/lyu-yu-2023/PDPTWT/{group}/{name}.txt"))
}

/// The columns of each non-blank line, read here independently of the importers.
fn columns(t: &str) -> Vec<Vec<String>> {
    t.lines()
        .map(|l| l.split_whitespace().map(str::to_string).collect::<Vec<_>>())
        .filter(|c| !c.is_empty())
        .collect()
}

fn num(s: &str) -> f64 {
    s.parse().unwrap()
}

fn node(sc: &Scenario, name: &str) -> u32 {
    sc.map
        .node(name)
        .unwrap_or_else(|| panic!("no node {name}"))
}

/// The scenario survives the file format's own validation and reads back the same.
fn round_trips(sc: &Scenario) {
    let back = read_scenario(&write_scenario(sc)).expect("an imported scenario is valid");
    assert_eq!(back.robots, sc.robots);
    assert_eq!(back.items, sc.items);
    assert_eq!(back.params, sc.params);
    assert_eq!(back.transfer_points, sc.transfer_points);
}

#[test]
fn li_lim_scenarios_say_what_the_files_say() {
    for name in ["lc101", "lr201", "lrc208", "lc204"] {
        let t = lilim_file(name);
        let cols = columns(&t);
        let sc = lilim::import(&t).unwrap();
        let (k, q, s) = (num(&cols[0][0]), num(&cols[0][1]), num(&cols[0][2]));
        let tasks = &cols[1..];
        assert_eq!(sc.map.len(), tasks.len(), "{name}: one node per task");
        assert_eq!(sc.robots.len(), k as usize, "{name}: K robots");
        let depot = &tasks[0];
        for r in &sc.robots {
            assert_eq!(r.capacity, q as u32);
            assert_eq!(r.speed, if s > 0.0 { s } else { 1.0 });
            assert_eq!(r.start, node(&sc, "0"));
            assert_eq!(r.end, Some(node(&sc, "0")));
            assert_eq!(r.available_from.0, num(&depot[4]));
            assert_eq!(r.end_latest.map(|t| t.0), Some(num(&depot[5])));
        }
        let pickups: Vec<&Vec<String>> = tasks
            .iter()
            .filter(|c| c[0] != "0" && c[7] == "0")
            .collect();
        assert_eq!(sc.items.len(), pickups.len(), "{name}: one item per pair");
        assert_eq!(2 * sc.items.len() + 1, tasks.len());
        for (it, p) in sc.items.iter().zip(&pickups) {
            let d = tasks.iter().find(|c| c[0] == p[8]).unwrap();
            assert_eq!(it.id, format!("{}-{}", p[0], d[0]));
            assert_eq!(sc.map.coords(it.pickup), (num(&p[1]), num(&p[2])));
            assert_eq!(sc.map.coords(it.dropoff), (num(&d[1]), num(&d[2])));
            assert_eq!(it.size as f64, num(&p[3]));
            assert_eq!(num(&d[3]), -num(&p[3]));
            assert_eq!(it.earliest.0, num(&p[4]));
            assert_eq!(it.pickup_latest.map(|t| t.0), Some(num(&p[5])));
            assert_eq!(it.dropoff_earliest.map(|t| t.0), Some(num(&d[4])));
            assert_eq!(it.latest.0, num(&d[5]));
            assert_eq!(it.pickup_duration.map(|t| t.0), Some(num(&p[6])));
            assert_eq!(it.dropoff_duration.map(|t| t.0), Some(num(&d[6])));
            assert_eq!(
                sc.window_kind(sc.item_index(&it.id).unwrap()),
                baton::model::WindowKind::Hard
            );
        }
        assert_eq!(sc.params.robot_fixed_cost, lilim::ROBOT_FIXED_COST);
        round_trips(&sc);
    }
}

/// Every action of the plan within its item's hard windows and every robot back in time,
/// checked here from the plan file alone (the checker checks the same, independently).
fn within_hard_windows(sc: &Scenario, plan: &PlanFile) {
    const EPS: f64 = 1e-6;
    for rp in &plan.robots {
        let robot = &sc.robots[sc.robot_index(&rp.id).unwrap()];
        for a in &rp.actions {
            let item = a
                .item
                .as_ref()
                .map(|id| &sc.items[sc.item_index(id).unwrap()]);
            match (a.kind, item) {
                (ActionKindWire::Retrieve, Some(it)) => {
                    assert!(a.time >= it.earliest.0 - EPS, "{} picked up early", it.id);
                    assert!(
                        a.time <= it.pickup_latest.unwrap().0 + EPS,
                        "{} picked up late",
                        it.id
                    );
                }
                (ActionKindWire::Deliver, Some(it)) => {
                    assert!(
                        a.time >= it.dropoff_earliest.unwrap().0 - EPS,
                        "{} early",
                        it.id
                    );
                    assert!(a.time <= it.latest.0 + EPS, "{} delivered late", it.id);
                }
                (ActionKindWire::End, _) => {
                    assert!(
                        a.time <= robot.end_latest.unwrap().0 + EPS,
                        "{} back late",
                        rp.id
                    );
                }
                _ => {}
            }
        }
    }
}

#[test]
fn li_lim_requests_are_all_served_in_time_by_at_most_k_robots() {
    let best = read_best_known(&text("li-lim/best-known.csv")).unwrap();
    assert_eq!(best.len(), 56);
    for name in ["lc101", "lr101", "lrc101", "lc201"] {
        let sc = lilim::import(&lilim_file(name)).unwrap();
        let (sched, _) = baton::auction::solve(
            &sc,
            baton::auction::AuctionOptions {
                transfers: false,
                joint: false,
                ..Default::default()
            },
        );
        let plan = plan_file(&sc, &sched);
        let report = check(&sc, &plan);
        assert!(report.is_valid(), "{name}: {report}");
        assert!(
            plan.rejected.is_empty(),
            "{name}: rejected {:?}",
            plan.rejected
        );
        assert_eq!(report.summary.delivered, sc.items.len(), "{name}");
        assert!(report.summary.robots_used <= sc.robots.len(), "{name}");
        assert_eq!(
            report.summary.transfers, 0,
            "{name}: PDPTW has no transfers"
        );
        within_hard_windows(&sc, &plan);

        let row = run_lilim(name, &sc, false, best.get(name).cloned(), None);
        assert!(row.valid(), "{name}: {row:?}");
        assert_eq!(row.outcome.vehicles, report.summary.robots_used);
        let b = &best[name];
        assert!(
            row.outcome.vehicles >= b.vehicles,
            "{name}: fewer vehicles than best known?"
        );
        let gap = row.gap_pct().unwrap();
        assert!((gap - 100.0 * (row.outcome.distance / b.distance - 1.0)).abs() < 1e-9);
    }
}

#[test]
fn pdpt_scenarios_say_what_the_files_say() {
    // PDPTWT: 3 requests, 4 vehicles, 4 stations, capacity 99.
    let t = pdptwt_file("3R-4K-4T-180L-1");
    let sc = pdpt::import(&t).unwrap();
    assert_eq!((sc.items.len(), sc.robots.len(), sc.map.len()), (3, 4, 18));
    let stations: Vec<String> = sc
        .transfer_points
        .as_ref()
        .unwrap()
        .iter()
        .map(|&n| sc.map.name(n))
        .collect();
    assert_eq!(stations, ["t0", "t1", "t2", "t3"]);
    let rows = columns(&t);
    let row = |name: &str| rows.iter().find(|c| c[0] == name).unwrap().clone();
    for (i, it) in sc.items.iter().enumerate() {
        let (p, d) = (row(&format!("p{i}")), row(&format!("d{i}")));
        assert_eq!(sc.map.coords(it.pickup), (num(&p[1]), num(&p[2])));
        assert_eq!(sc.map.coords(it.dropoff), (num(&d[1]), num(&d[2])));
        assert_eq!(
            (it.earliest.0, it.pickup_latest.unwrap().0),
            (num(&p[3]), num(&p[4]))
        );
        assert_eq!(
            (it.dropoff_earliest.unwrap().0, it.latest.0),
            (num(&d[3]), num(&d[4]))
        );
        assert_eq!(it.size as f64, num(&p[5]));
    }
    for (k, r) in sc.robots.iter().enumerate() {
        assert_eq!(sc.map.name(r.start), format!("o{k}"));
        assert_eq!(r.end.map(|e| sc.map.name(e)), Some(format!("e{k}")));
        assert_eq!(r.end_latest.unwrap().0, num(&row(&format!("e{k}"))[4]));
        assert_eq!(r.capacity, 99);
    }
    assert_eq!(sc.params.transfer_cost, 0.0);
    round_trips(&sc);

    // Ghilas: one capacity per vehicle, stations written twice, service times.
    let t = text("pdpt/ghilas-2018-pdptw-t/Ghilas_A_R20-K8-T2.txt");
    let sc = pdpt::import(&t).unwrap();
    let rows = columns(&t);
    assert_eq!((sc.items.len(), sc.robots.len()), (20, 8));
    assert_eq!(sc.map.len(), 40 + 16 + 2, "tf rows are not nodes");
    assert!(sc.map.node("tf.0").is_none());
    let caps: Vec<u32> = (0..8)
        .map(|k| num(&rows.iter().find(|c| c[0] == format!("o{k}")).unwrap()[7]) as u32)
        .collect();
    assert_eq!(
        sc.robots.iter().map(|r| r.capacity).collect::<Vec<_>>(),
        caps
    );
    let p0 = rows.iter().find(|c| c[0] == "p0").unwrap();
    assert_eq!(sc.items[0].pickup_duration.unwrap().0, num(&p0[6]));
    let longest = rows
        .iter()
        .filter(|c| c[0].starts_with("ts."))
        .map(|c| num(&c[6]))
        .fold(0.0, f64::max);
    assert_eq!(sc.params.transfer_duration.0, longest);
    round_trips(&sc);

    // PDPT: different start and end depots, windows [0, 999].
    let t = text("pdpt/lyu-yu-2023/PDPT/PDPT-R5-K2-T1/PDPT-R5-K2-T1-Q100-0.txt");
    let sc = pdpt::import(&t).unwrap();
    assert_eq!((sc.items.len(), sc.robots.len(), sc.map.len()), (5, 2, 15));
    assert_eq!(sc.robots[0].capacity, 100);
    round_trips(&sc);
}

#[test]
fn pdpt_plans_with_and_without_transfers_are_checker_valid() {
    let published = read_published(&text("pdpt/best-published.csv")).unwrap();
    for name in ["3R-4K-4T-180L-1", "3R-4K-5T-240S-4", "3R-4K-4T-300M-7"] {
        let sc = pdpt::import(&pdptwt_file(name)).unwrap();
        let with = run(&sc, true);
        let without = run(&sc, false);
        assert_eq!(with.violations, 0, "{name}: {:?}", with.first_violation);
        assert_eq!(
            without.violations, 0,
            "{name}: {:?}",
            without.first_violation
        );
        let best = published[name].objective.unwrap();
        if with.solved() {
            // The published optimum allows waiting at stations: no Baton plan beats it.
            assert!(
                with.cost >= best - 1e-6,
                "{name}: {} below the optimum {best}",
                with.cost
            );
        }
    }
    // An instance where the transfer-free optimum (448.74) is far above the published one
    // (349.91): a hand-over at a station pays.
    let sc = pdpt::import(&pdptwt_file("3R-4K-4T-180L-1")).unwrap();
    let (with, without) = (run(&sc, true), run(&sc, false));
    assert!(with.solved() && without.solved());
    assert!(
        with.transfers > 0 && with.cost < without.cost,
        "{with:?} {without:?}"
    );
}

fn lilim_error(t: &str) -> ImportError {
    lilim::import(t).expect_err("a malformed file is refused")
}

/// Replaces line `n` (1-based) of `t`.
fn with_line(t: &str, n: usize, line: &str) -> String {
    let mut lines: Vec<&str> = t.lines().collect();
    lines[n - 1] = line;
    lines.join("\n")
}

#[test]
fn malformed_li_lim_files_name_the_line() {
    let t = lilim_file("lc101");
    // Line 5 of lc101 is pickup 3, whose delivery 75 is on line 77.
    assert!(t
        .lines()
        .nth(4)
        .unwrap()
        .starts_with("3\t42\t66\t10\t65\t146\t90\t0\t75"));
    let cases: [(usize, &str, &str); 8] = [
        (1, "25\t200", code::MISSING_FIELD),
        (5, "3\t42\t66\t10\t65\t146\t90\t0", code::MISSING_FIELD),
        (5, "3\t42\t66\t10\t65\t146\t90\t0\t75\t9", code::EXTRA_FIELD),
        (
            5,
            "3\t42\tsixty\t10\t65\t146\t90\t0\t75",
            code::NOT_A_NUMBER,
        ),
        (
            5,
            "3\t42\t66\t10\t165\t146\t90\t0\t75",
            code::INVERTED_WINDOW,
        ),
        (5, "3\t42\t66\t300\t65\t146\t90\t0\t75", code::CANNOT_CARRY),
        (5, "3\t42\t66\t10\t65\t146\t90\t0\t999", code::UNKNOWN_TASK),
        (5, "2\t42\t66\t10\t65\t146\t90\t0\t75", code::DUPLICATE_ID),
    ];
    for (line, text, code) in cases {
        let err = lilim_error(&with_line(&t, line, text));
        assert!(
            err.has(code, line),
            "line {line} `{text}`: expected {code}, got {err}"
        );
        assert!(
            err.to_string().contains(&format!("line {line}: [{code}]")),
            "{err}"
        );
    }
    // A delivery whose demand does not cancel its pickup's: the delivery's line.
    let delivery = t.lines().nth(76).unwrap().replace("-10", "-11");
    let err = lilim_error(&with_line(&t, 77, &delivery));
    assert!(err.has(code::BAD_PAIR, 77), "{err}");
    // Several problems at once, each on its line, none repeated for a broken line's partner.
    let two = with_line(
        &with_line(&t, 5, "3\t42\tsixty\t10\t65\t146\t90\t0\t75"),
        9,
        "7",
    );
    let err = lilim_error(&two);
    assert_eq!(err.problems.len(), 2, "{err}");
    assert!(
        err.has(code::NOT_A_NUMBER, 5) && err.has(code::MISSING_FIELD, 9),
        "{err}"
    );
    assert!(lilim_error("").has(code::BAD_HEADER, 0));
}

#[test]
fn malformed_pdpt_files_name_the_line() {
    let t = pdptwt_file("3R-4K-4T-180L-1");
    // Line 5 is p0, line 8 d0, line 9 d1, line 19 t0 (line 3 is blank).
    assert!(t.lines().nth(4).unwrap().starts_with("p0\t"));
    let err = |s: &str| pdpt::import(s).expect_err("a malformed file is refused");
    let cases: [(usize, &str, &str); 6] = [
        (5, "p0\t26\t91\t0\t110", code::MISSING_FIELD),
        (5, "p0\t26\t91\t0\tsoon\t1", code::NOT_A_NUMBER),
        (5, "p0\t26\t91\t120\t110\t1", code::INVERTED_WINDOW),
        (5, "p0\t26\t91\t0\t110\t100", code::CANNOT_CARRY),
        (8, "d0\t53\t27\t70\t180\t-2", code::BAD_PAIR),
        (9, "x1\t97\t13\t78\t180\t-1", code::INVALID_VALUE),
    ];
    for (line, text, code) in cases {
        let e = err(&with_line(&t, line, text));
        assert!(
            e.has(code, line),
            "line {line} `{text}`: expected {code}, got {e}"
        );
    }
    // A station open less than the items' windows cannot be represented.
    let e = err(&with_line(&t, 19, "t0\t60\t90\t0\t100\t0"));
    assert!(e.has(code::UNSUPPORTED, 19), "{e}");
    // A row the header counts but the file lacks: reported on the header's values line.
    let e = err(&with_line(&t, 2, "4\t4\t4\t99"));
    assert!(e.has(code::UNKNOWN_TASK, 2), "{e}");
    let e = err(&with_line(&t, 1, "requests\tvehicles\tstations\tcapacity"));
    assert!(e.has(code::BAD_HEADER, 1), "{e}");
}
