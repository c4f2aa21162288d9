//! The planner against exhaustive search on tiny, transfer-free cases.
//!
//! The brute force shares no code with the planner's insertion, delta evaluation or temporal
//! network: it builds each candidate plan itself, times it with its own forward pass (on a chain
//! without transfers the earliest times are optimal: lateness only grows with time and every
//! upper bound is best met early), writes the whole schedule as a plan file with its own code,
//! and lets the independent checker judge validity and cost.
//! - `insertion_matches_exhaustive_search`: [`best_insertion`] over every robot finds the same
//!   least cost as every position pair on every robot, and `None` exactly when no pair is valid.
//! - `auction_never_beats_the_optimum`: on one robot, the auction's plan costs at least the best
//!   ordering of all Retrieve/Deliver sequences of the items it accepted.

mod common;

use baton::auction::{solve, Auction};
use baton::check::{check, Report, Rule};
use baton::delta::Evaluator;
use baton::format::plan::{ActionEntry, ActionKindWire as K, PlanFile, RobotPlan, PLAN_FORMAT};
use baton::insert::best_insertion;
use baton::map::NodeId;
use baton::model::{ItemIdx, Scenario};
use baton::schedule::{ActionKind, Schedule};
use baton::stn::{refresh_all, Stn};
use common::{close, describe, no_transfers, scenarios, GenOpts, Windows};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// One action of a brute-force plan (Start and End included).
#[derive(Clone, Copy, Debug)]
struct Act {
    kind: K,
    item: Option<ItemIdx>,
    loc: Option<NodeId>,
    carried: bool,
}

fn start_act(sc: &Scenario, r: usize) -> Act {
    Act {
        kind: K::Start,
        item: None,
        loc: Some(sc.robots[r].start),
        carried: false,
    }
}

fn end_act(sc: &Scenario, r: usize) -> Act {
    Act {
        kind: K::End,
        item: None,
        loc: sc.robots[r].end,
        carried: false,
    }
}

fn retrieve_act(sc: &Scenario, m: ItemIdx) -> Act {
    Act {
        kind: K::Retrieve,
        item: Some(m),
        loc: Some(sc.items[m].pickup),
        carried: false,
    }
}

fn deliver_act(sc: &Scenario, m: ItemIdx) -> Act {
    Act {
        kind: K::Deliver,
        item: Some(m),
        loc: Some(sc.items[m].dropoff),
        carried: false,
    }
}

/// The kinds, items and places of a planner schedule (nothing it computed).
fn plans_of(sc: &Scenario, sched: &Schedule) -> Vec<Vec<Act>> {
    sched
        .plans
        .iter()
        .map(|p| {
            p.actions
                .iter()
                .map(|a| {
                    let kind = match a.kind {
                        ActionKind::Start => K::Start,
                        ActionKind::Retrieve => K::Retrieve,
                        ActionKind::Deliver => K::Deliver,
                        ActionKind::End => K::End,
                        other => panic!("brute force cases are transfer-free, found {other:?}"),
                    };
                    let loc = match kind {
                        K::Start => Some(sc.robots[p.robot].start),
                        K::End => sc.robots[p.robot].end,
                        _ => a.loc,
                    };
                    Act {
                        kind,
                        item: a.item,
                        loc,
                        carried: a.carried,
                    }
                })
                .collect()
        })
        .collect()
}

fn duration(sc: &Scenario, a: &Act) -> f64 {
    match (a.kind, a.item) {
        (K::Retrieve, Some(_)) if a.carried => 0.0,
        (K::Retrieve, Some(m)) => sc.retrieve_duration(m).0,
        (K::Deliver, Some(m)) => sc.deliver_duration(m).0,
        _ => 0.0,
    }
}

/// Earliest lawful start of an action that the robot reaches at `arrive`.
fn earliest(sc: &Scenario, a: &Act, arrive: f64) -> f64 {
    match (a.kind, a.item) {
        (K::Retrieve, Some(m)) if !a.carried => arrive.max(sc.items[m].earliest.0),
        (K::Deliver, Some(m)) => {
            let it = &sc.items[m];
            let lo = it
                .dropoff_earliest
                .map_or(it.earliest.0, |d| d.0.max(it.earliest.0));
            arrive.max(lo)
        }
        _ => arrive,
    }
}

/// A robot's plan timed by a forward pass.
fn timed(sc: &Scenario, r: usize, acts: &[Act]) -> RobotPlan {
    let robot = &sc.robots[r];
    let mut t = robot.available_from.0;
    let mut out = Vec::with_capacity(acts.len());
    for (i, a) in acts.iter().enumerate() {
        if i > 0 {
            let prev = &acts[i - 1];
            let drive = match (prev.loc, a.loc) {
                (Some(x), Some(y)) => sc.map.dist(x, y).0 / robot.speed,
                _ => 0.0,
            };
            t = earliest(sc, a, t + duration(sc, prev) + drive);
        }
        out.push(ActionEntry {
            id: None,
            kind: a.kind,
            item: a.item.map(|m| sc.items[m].id.clone()),
            partner: None,
            location: a.loc.map(|n| sc.map.name(n)),
            time: t,
            duration: duration(sc, a),
            carried: a.carried,
        });
    }
    RobotPlan {
        id: robot.id.clone(),
        actions: out,
        died_at: None,
    }
}

fn file_of(sc: &Scenario, plans: &[Vec<Act>], rejected: &[ItemIdx]) -> PlanFile {
    PlanFile {
        format: PLAN_FORMAT.into(),
        robots: plans
            .iter()
            .enumerate()
            .map(|(r, acts)| timed(sc, r, acts))
            .collect(),
        rejected: rejected.iter().map(|&m| sc.items[m].id.clone()).collect(),
        ..PlanFile::default()
    }
}

/// Violations other than the summary's (the brute force leaves the summary to the checker).
fn faults(rep: &Report) -> impl Iterator<Item = &baton::check::Violation> {
    rep.violations.iter().filter(|v| v.rule != Rule::Cost)
}

/// Checker cost of the plans, or `None` when the checker finds any fault.
fn price(sc: &Scenario, plans: &[Vec<Act>], rejected: &[ItemIdx]) -> Option<f64> {
    let rep = check(sc, &file_of(sc, plans, rejected));
    let clean = faults(&rep).next().is_none();
    clean.then_some(rep.summary.cost)
}

fn config(cases: u32) -> ProptestConfig {
    let c = common::proptest_config(cases);
    ProptestConfig {
        // The insertion cases skip scenarios whose last item starts aboard (about one in six),
        // so a long hunt needs room for as many skips as its cases bring.
        max_global_rejects: (c.cases / 2).max(1024),
        ..c
    }
}

fn tiny(windows: Windows, max_robots: usize) -> GenOpts {
    GenOpts {
        max_robots,
        min_items: 1,
        max_items: 4,
        windows,
        carrying: true,
        cheap_transfers: false,
    }
}

/// Plans every item but the last without transfers, then compares the planner's best insertion
/// of the last item with exhaustive search.
fn insertion_case(sc: &Scenario) -> Result<(), TestCaseError> {
    let m = sc.items.len() - 1;
    prop_assume!(sc.robots.iter().all(|r| !r.carrying.contains(&m)));
    let mut sched = Schedule::empty(sc);
    refresh_all(sc, &mut sched, &mut Stn::default()).expect("empty plans");
    let mut pending: Vec<ItemIdx> = (0..m).collect();
    Auction::new(no_transfers()).run(sc, &mut sched, &mut pending);
    let rejected: Vec<ItemIdx> = sched.rejected.iter().map(|r| r.item).collect();

    // The schedule as it stands, through the brute force's own conversion: only the new item
    // may be faulted (it is not accounted for yet).
    let base = plans_of(sc, &sched);
    let rep = check(sc, &file_of(sc, &base, &rejected));
    let extra: Vec<_> = faults(&rep)
        .filter(|v| !(v.rule == Rule::Accounting && v.item.as_deref() == Some(&*sc.items[m].id)))
        .collect();
    prop_assert!(
        extra.is_empty(),
        "base schedule: {extra:?}{}",
        describe(sc, &sched)
    );
    let base_cost = rep.summary.cost;
    prop_assert!(
        close(base_cost, sched.cost().0, 1e-9),
        "base cost: brute force {base_cost}, planner {}",
        sched.cost().0
    );

    // The planner: best insertion over every robot.
    let mut ev = Evaluator::default();
    let mut scratch = Vec::new();
    let planner = (0..sc.robots.len())
        .filter_map(|r| best_insertion(sc, &sched, r, m, &mut ev, &mut scratch).map(|i| (r, i)))
        .min_by(|a, b| a.1.delta.0.total_cmp(&b.1.delta.0));

    // Exhaustive: the Retrieve after action i and the Deliver after action j ≥ i of the plan.
    let mut best: Option<(f64, usize, usize, usize)> = None;
    for r in 0..base.len() {
        let n = base[r].len();
        for i in 0..n - 1 {
            for j in i..n - 1 {
                let mut seq = Vec::with_capacity(n + 2);
                seq.extend_from_slice(&base[r][..=i]);
                seq.push(retrieve_act(sc, m));
                seq.extend_from_slice(&base[r][i + 1..=j]);
                seq.push(deliver_act(sc, m));
                seq.extend_from_slice(&base[r][j + 1..]);
                let mut plans = base.clone();
                plans[r] = seq;
                if let Some(c) = price(sc, &plans, &rejected) {
                    if best.is_none_or(|b| c < b.0) {
                        best = Some((c, r, i, j));
                    }
                }
            }
        }
    }
    match (planner, best) {
        (None, None) => {}
        (Some((r, ins)), Some((c, br, bi, bj))) => {
            let total = base_cost + ins.delta.0;
            prop_assert!(
                close(total, c, 1e-9),
                "planner: robot {r} after ({}, {}) costs {total}; brute force: robot {br} after \
                 ({bi}, {bj}) costs {c}; plan:{}",
                ins.after_pickup,
                ins.after_deliver,
                describe(sc, &sched)
            );
        }
        (p, b) => prop_assert!(
            false,
            "planner {p:?} but brute force {b:?}; plan:{}",
            describe(sc, &sched)
        ),
    }
    Ok(())
}

/// Every Retrieve/Deliver ordering of `items` for robot 0 (after its carried Retrieves; items
/// aboard at the start only need delivering), priced by the checker; the least cost of a valid
/// one.
fn optimum(sc: &Scenario, items: &[ItemIdx], rejected: &[ItemIdx]) -> Option<f64> {
    let mut prefix = vec![start_act(sc, 0)];
    let carried = &sc.robots[0].carrying;
    prefix.extend(carried.iter().map(|&m| Act {
        carried: true,
        loc: Some(sc.robots[0].start),
        ..retrieve_act(sc, m)
    }));
    let to_get: Vec<ItemIdx> = items
        .iter()
        .copied()
        .filter(|m| !carried.contains(m))
        .collect();
    let aboard: Vec<ItemIdx> = carried.clone();
    let mut best = None;
    orderings(sc, &mut prefix, to_get, aboard, rejected, &mut best);
    best
}

fn orderings(
    sc: &Scenario,
    seq: &mut Vec<Act>,
    to_get: Vec<ItemIdx>,
    aboard: Vec<ItemIdx>,
    rejected: &[ItemIdx],
    best: &mut Option<f64>,
) {
    if to_get.is_empty() && aboard.is_empty() {
        seq.push(end_act(sc, 0));
        if let Some(c) = price(sc, std::slice::from_ref(seq), rejected) {
            if best.is_none_or(|b| c < b) {
                *best = Some(c);
            }
        }
        seq.pop();
        return;
    }
    for k in 0..to_get.len() {
        let m = to_get[k];
        let mut rest = to_get.clone();
        rest.remove(k);
        let mut on = aboard.clone();
        on.push(m);
        seq.push(retrieve_act(sc, m));
        orderings(sc, seq, rest, on, rejected, best);
        seq.pop();
    }
    for k in 0..aboard.len() {
        let m = aboard[k];
        let mut on = aboard.clone();
        on.remove(k);
        seq.push(deliver_act(sc, m));
        orderings(sc, seq, to_get.clone(), on, rejected, best);
        seq.pop();
    }
}

fn auction_case(sc: &Scenario) -> Result<(), TestCaseError> {
    for opts in [baton::auction::AuctionOptions::default(), no_transfers()] {
        let (sched, _) = solve(sc, opts);
        let rejected: Vec<ItemIdx> = sched.rejected.iter().map(|r| r.item).collect();
        let accepted: Vec<ItemIdx> = (0..sc.items.len())
            .filter(|m| !rejected.contains(m))
            .collect();
        let cost = sched.cost().0;
        let opt = optimum(sc, &accepted, &rejected);
        prop_assert!(
            opt.is_some(),
            "no valid ordering, yet the auction planned one"
        );
        let opt = opt.unwrap_or_default();
        prop_assert!(
            cost >= opt - 1e-9 * opt.abs().max(1.0),
            "auction {cost} beats the optimum {opt}: plan:{}",
            describe(sc, &sched)
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(200))]

    #[test]
    fn insertion_matches_exhaustive_search_soft(sc in scenarios(tiny(Windows::Soft, 3))) {
        insertion_case(&sc)?;
    }

    #[test]
    fn insertion_matches_exhaustive_search_hard(sc in scenarios(tiny(Windows::Hard, 3))) {
        insertion_case(&sc)?;
    }
}

proptest! {
    #![proptest_config(config(100))]

    #[test]
    fn insertion_matches_exhaustive_search_mixed(sc in scenarios(tiny(Windows::Mixed, 3))) {
        insertion_case(&sc)?;
    }

    #[test]
    fn auction_never_beats_the_optimum_soft(sc in scenarios(tiny(Windows::Soft, 1))) {
        auction_case(&sc)?;
    }

    #[test]
    fn auction_never_beats_the_optimum_hard(sc in scenarios(tiny(Windows::Hard, 1))) {
        auction_case(&sc)?;
    }
}
