//! The MIP against exhaustive search on tiny scenarios, against the auction without transfers,
//! and under a time limit.
//!
//! The brute force shares no code with the MIP or the planner: it enumerates every assignment of
//! items to robots (or, under hard windows, to nobody) and every Retrieve/Deliver order on each
//! robot, times each plan with its own forward pass (on a transfer-free chain the earliest times
//! are optimal: lateness only grows with time and every upper bound is best met early), and lets
//! Baton's independent checker judge validity and cost. The best is the most items served, then
//! the least cost — the MIP's lexicographic objective.

use baton::auction::{solve as auction, AuctionOptions};
use baton::check::{check, Rule};
use baton::format::plan::{ActionEntry, ActionKindWire as K, PlanFile, RobotPlan, PLAN_FORMAT};
use baton::format::{plan_file, read_scenario};
use baton::model::{ItemIdx, Scenario, WindowKind};
use baton_mip::{solve, MipOptions, Status};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Windows {
    Hard,
    Soft,
    Mixed,
}

/// A random tiny scenario on a 4×4 grid: 1–2 robots, 1–3 items, some aboard at the start,
/// durations, sizes, capacities, stations and optional window bounds drawn from `seed`.
fn tiny(seed: u64, windows: Windows) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let node = |rng: &mut ChaCha8Rng| format!("{},{}", rng.gen_range(0..=4), rng.gen_range(0..=4));
    let nr = rng.gen_range(1..=2);
    let ni = rng.gen_range(1..=3);
    let kind = |rng: &mut ChaCha8Rng| match windows {
        Windows::Hard => "hard",
        Windows::Soft => "soft",
        Windows::Mixed => {
            if rng.gen_bool(0.5) {
                "hard"
            } else {
                "soft"
            }
        }
    };
    let mut robots = Vec::new();
    let mut starts = Vec::new();
    let mut caps = Vec::new();
    for r in 0..nr {
        let start = node(&mut rng);
        let end = if rng.gen_bool(0.5) {
            format!("\"{}\"", node(&mut rng))
        } else {
            "null".to_string()
        };
        let cap = rng.gen_range(1..=2);
        let speed = [1.0, 2.0][rng.gen_range(0..2)];
        let avail = rng.gen_range(0..=2);
        starts.push(start.clone());
        caps.push(cap);
        robots.push((
            format!(
                r#"{{ "id": "r{r}", "start": "{start}", "end": {end}, "capacity": {cap}, "speed": {speed}, "budget": 3, "available_from": {avail}"#
            ),
            Vec::<String>::new(),
        ));
    }
    let mut items = Vec::new();
    for m in 0..ni {
        // The first item may already be aboard robot 0 (if it fits).
        let aboard = m == 0 && rng.gen_bool(0.3);
        let max_cap = caps.iter().copied().max().unwrap_or(1);
        let size = if rng.gen_bool(0.2) { max_cap } else { 1 };
        let pickup = if aboard {
            starts[0].clone()
        } else {
            node(&mut rng)
        };
        let dropoff = node(&mut rng);
        let earliest = if aboard { 0 } else { rng.gen_range(0..=6) };
        let latest = earliest + rng.gen_range(3..=14);
        let mut extra = String::new();
        if rng.gen_bool(0.2) {
            extra.push_str(&format!(
                r#", "pickup_latest": {}"#,
                earliest + rng.gen_range(0..=4)
            ));
        }
        if rng.gen_bool(0.2) {
            let d = (earliest + rng.gen_range(0..=6)).min(latest);
            extra.push_str(&format!(r#", "dropoff_earliest": {d}"#));
        }
        if rng.gen_bool(0.3) {
            extra.push_str(&format!(r#", "pickup_duration": {}"#, rng.gen_range(1..=2)));
        }
        let w = kind(&mut rng);
        items.push(format!(
            r#"{{ "id": "m{m}", "pickup": "{pickup}", "dropoff": "{dropoff}", "earliest": {earliest}, "latest": {latest}, "release": 0, "size": {size}, "windows": "{w}"{extra} }}"#
        ));
        if aboard && size <= caps[0] {
            robots[0].1.push(format!("\"m{m}\""));
        }
    }
    let robots: Vec<String> = robots
        .into_iter()
        .map(|(head, carrying)| format!(r#"{head}, "carrying": [{}] }}"#, carrying.join(", ")))
        .collect();
    let deliver = rng.gen_range(0..=1);
    let k_late = [0.5, 3.0][rng.gen_range(0..2)];
    let fixed = [0.0, 2.0][rng.gen_range(0..2)];
    let json = format!(
        r#"{{ "format": "baton-scenario/1",
  "map": {{ "kind": "grid", "width": 4, "height": 4, "block": 1 }},
  "params": {{ "windows": "soft", "k_late": {k_late}, "distance_cost": 1, "transfer_cost": 4,
              "robot_fixed_cost": {fixed}, "retrieve_duration": 0, "deliver_duration": {deliver},
              "transfer_duration": 0 }},
  "robots": [{}],
  "items": [{}] }}"#,
        robots.join(", "),
        items.join(", ")
    );
    read_scenario(&json).unwrap_or_else(|e| panic!("generator wrote a bad scenario: {e:?}\n{json}"))
}

/// One brute-force action.
#[derive(Clone, Copy, Debug)]
struct Act {
    kind: K,
    item: Option<ItemIdx>,
    carried: bool,
}

fn timed(sc: &Scenario, r: usize, acts: &[Act]) -> RobotPlan {
    let robot = &sc.robots[r];
    let loc = |a: &Act| match a.kind {
        K::Start => Some(robot.start),
        K::End => robot.end,
        K::Retrieve if a.carried => Some(robot.start),
        K::Retrieve => a.item.map(|m| sc.items[m].pickup),
        _ => a.item.map(|m| sc.items[m].dropoff),
    };
    let dur = |a: &Act| match (a.kind, a.item) {
        (K::Retrieve, Some(m)) if !a.carried => sc.retrieve_duration(m).0,
        (K::Deliver, Some(m)) => sc.deliver_duration(m).0,
        _ => 0.0,
    };
    let mut t = robot.available_from.0;
    let mut out: Vec<ActionEntry> = Vec::new();
    for (i, a) in acts.iter().enumerate() {
        if i > 0 {
            let p = &acts[i - 1];
            let drive = match (loc(p), loc(a)) {
                (Some(x), Some(y)) => sc.map.dist(x, y).0 / robot.speed,
                _ => 0.0,
            };
            t += dur(p) + drive;
            if let Some(m) = a.item {
                let it = &sc.items[m];
                let lo = match a.kind {
                    K::Retrieve if a.carried => f64::NEG_INFINITY,
                    K::Retrieve => it.earliest.0,
                    _ => it
                        .dropoff_earliest
                        .map_or(it.earliest.0, |d| d.0.max(it.earliest.0)),
                };
                t = t.max(lo);
            }
        }
        out.push(ActionEntry {
            id: None,
            kind: a.kind,
            item: a.item.map(|m| sc.items[m].id.clone()),
            partner: None,
            location: loc(a).map(|n| sc.map.name(n)),
            time: t,
            duration: dur(a),
            carried: a.carried,
        });
    }
    RobotPlan {
        id: robot.id.clone(),
        actions: out,
        died_at: None,
    }
}

/// Checker cost of a transfer-free plan, `None` when the checker finds any fault.
fn price(sc: &Scenario, plans: &[Vec<Act>], rejected: &[ItemIdx]) -> Option<f64> {
    let file = PlanFile {
        format: PLAN_FORMAT.into(),
        robots: plans
            .iter()
            .enumerate()
            .map(|(r, a)| timed(sc, r, a))
            .collect(),
        rejected: rejected.iter().map(|&m| sc.items[m].id.clone()).collect(),
        ..PlanFile::default()
    };
    let rep = check(sc, &file);
    rep.violations
        .iter()
        .all(|v| v.rule == Rule::Cost)
        .then_some(rep.summary.cost)
}

/// Every order of Retrieve/Deliver for a robot carrying `aboard` and collecting `to_get`.
fn orders(to_get: &[ItemIdx], aboard: &[ItemIdx]) -> Vec<Vec<Act>> {
    fn rec(seq: &mut Vec<Act>, to_get: Vec<ItemIdx>, on: Vec<ItemIdx>, out: &mut Vec<Vec<Act>>) {
        if to_get.is_empty() && on.is_empty() {
            let mut s = seq.clone();
            s.push(Act {
                kind: K::End,
                item: None,
                carried: false,
            });
            out.push(s);
            return;
        }
        for k in 0..to_get.len() {
            let mut rest = to_get.clone();
            let m = rest.remove(k);
            let mut on2 = on.clone();
            on2.push(m);
            seq.push(Act {
                kind: K::Retrieve,
                item: Some(m),
                carried: false,
            });
            rec(seq, rest, on2, out);
            seq.pop();
        }
        for k in 0..on.len() {
            let mut on2 = on.clone();
            let m = on2.remove(k);
            seq.push(Act {
                kind: K::Deliver,
                item: Some(m),
                carried: false,
            });
            rec(seq, to_get.clone(), on2, out);
            seq.pop();
        }
    }
    let mut seq = vec![Act {
        kind: K::Start,
        item: None,
        carried: false,
    }];
    seq.extend(aboard.iter().map(|&m| Act {
        kind: K::Retrieve,
        item: Some(m),
        carried: true,
    }));
    let mut out = Vec::new();
    rec(&mut seq, to_get.to_vec(), aboard.to_vec(), &mut out);
    out
}

/// The best (served, cost) over every assignment and order.
fn brute_force(sc: &Scenario) -> Option<(usize, f64)> {
    let nr = sc.robots.len();
    let free: Vec<ItemIdx> = (0..sc.items.len())
        .filter(|m| !sc.robots.iter().any(|r| r.carrying.contains(m)))
        .collect();
    // Choice per free item: a robot, or nobody (hard windows only).
    let choices = nr + 1;
    let mut best: Option<(usize, f64)> = None;
    let total = choices.pow(free.len() as u32);
    for code in 0..total {
        let mut c = code;
        let mut assign = vec![Vec::new(); nr];
        let mut rejected = Vec::new();
        let mut ok = true;
        for &m in &free {
            let ch = c % choices;
            c /= choices;
            if ch == nr {
                if sc.window_kind(m) != WindowKind::Hard {
                    ok = false;
                }
                rejected.push(m);
            } else {
                assign[ch].push(m);
            }
        }
        if !ok {
            continue;
        }
        let served = sc.items.len() - rejected.len();
        if best.is_some_and(|b| served < b.0) {
            continue;
        }
        // Every combination of one order per robot, priced whole by the checker.
        let per_robot: Vec<Vec<Vec<Act>>> = (0..nr)
            .map(|r| orders(&assign[r], &sc.robots[r].carrying))
            .collect();
        let mut cost: Option<f64> = None;
        let mut idx = vec![0usize; nr];
        'combos: loop {
            let plans: Vec<Vec<Act>> = (0..nr).map(|r| per_robot[r][idx[r]].clone()).collect();
            if let Some(c) = price(sc, &plans, &rejected) {
                if cost.is_none_or(|b| c < b) {
                    cost = Some(c);
                }
            }
            for r in 0..nr {
                idx[r] += 1;
                if idx[r] < per_robot[r].len() {
                    continue 'combos;
                }
                idx[r] = 0;
            }
            break;
        }
        let Some(cost) = cost else {
            continue;
        };
        let better = match best {
            None => true,
            Some((s, c)) => served > s || cost < c,
        };
        if better {
            best = Some((served, cost));
        }
    }
    best
}

fn mip_case(seed: u64, windows: Windows) {
    let sc = tiny(seed, windows);
    let out = solve(&sc, &MipOptions::default()).expect("solve");
    let best = brute_force(&sc);
    let Some((served, cost)) = best else {
        assert_eq!(
            out.solved.status,
            Status::Infeasible,
            "seed {seed}: brute force finds no plan"
        );
        return;
    };
    assert_eq!(out.solved.status, Status::Optimal, "seed {seed}");
    assert_eq!(out.solved.gap, Some(0.0), "seed {seed}");
    let sched = out.schedule.expect("an optimal solve has a schedule");
    let plan = plan_file(&sc, &sched);
    let rep = check(&sc, &plan);
    assert!(rep.is_valid(), "seed {seed}: MIP plan invalid: {rep}");
    let mip_served = sc.items.len() - sched.rejected.len();
    assert_eq!(mip_served, served, "seed {seed}: items served");
    let tol = 1e-6 * cost.abs().max(1.0);
    assert!(
        (rep.summary.cost - cost).abs() <= tol,
        "seed {seed}: MIP {} vs brute force {cost}",
        rep.summary.cost
    );
    // The auction without transfers never does better.
    let (a, _) = auction(
        &sc,
        AuctionOptions {
            transfers: false,
            joint: false,
            ..AuctionOptions::default()
        },
    );
    let a_served = sc.items.len() - a.rejected.len();
    assert!(a_served <= mip_served, "seed {seed}: auction serves more");
    if a_served == mip_served {
        assert!(
            rep.summary.cost <= a.cost().0 + tol,
            "seed {seed}: auction {} beats MIP {}",
            a.cost().0,
            rep.summary.cost
        );
    }
}

fn cases() -> u64 {
    std::env::var("MIP_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40)
}

#[test]
fn mip_equals_brute_force_hard() {
    for seed in 0..cases() {
        mip_case(seed, Windows::Hard);
    }
}

#[test]
fn mip_equals_brute_force_soft() {
    for seed in 0..cases() {
        mip_case(1000 + seed, Windows::Soft);
    }
}

#[test]
fn mip_equals_brute_force_mixed() {
    for seed in 0..cases() {
        mip_case(2000 + seed, Windows::Mixed);
    }
}
