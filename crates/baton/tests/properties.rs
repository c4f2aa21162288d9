//! Properties of the planner on random small scenarios (grids, point sets and graphs; hard, soft
//! and mixed windows; carried items, stations, late starts, depot horizons), each judged by the
//! independent checker:
//! - every plan `solve` produces is valid, with and without transfers;
//! - under hard windows no accepted item is late, and only hard items are rejected;
//! - the planner's own cost is the checker's;
//! - transfer rounds on a finished schedule never raise its cost;
//! - the bid cache changes nothing;
//! - action ids are unique;
//! - every bid's predicted cost change (insertion, transfer, joint) is the change its move makes
//!   when applied, and the result is still valid;
//! - the transfer search's and the insertion search's lower bounds skip no better bid: they
//!   find what pricing every candidate finds;
//! - the evaluator's shortcuts (untied chains, moves that only insert actions) price every
//!   insertion into a tied plan as timing the whole region does.

mod common;

use baton::auction::{solve, Auction, AuctionOptions};
use baton::check::Rule;
use baton::delta::Evaluator;
use baton::format::plan_file;
use baton::insert::{
    best_insertion, carried_delivery_move, fixed_prefix, insertion_move, item_actions, materialize,
    Insertion,
};
use baton::map::NodeId;
use baton::model::{ItemIdx, Scenario, WindowKind};
use baton::moves::{apply, capacity_ok, custody, Move};
use baton::schedule::{Action, ActionKind, Rejection, Schedule};
use baton::stn::{component, components, refresh_all, Stn};
use baton::transfer::{best_joint, best_transfer, holder_side, Part, TransferScratch};
use baton::units::{Cost, Time};
use common::{
    cancel_a_handed_over_item, close, describe, even_robots_wait_until, handover_waits,
    no_transfers, report, robots_progress_to, rounds_and_moves, scenarios, GenOpts, Windows,
};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use std::collections::HashSet;

/// Cases per property on small scenarios.
const CASES: u32 = 2048;
/// Cases of the larger-fleet property.
const MEDIUM_CASES: u32 = 64;

/// Fails the case, printing every violation and the plan, when the checker rejects it.
fn valid(sc: &Scenario, sched: &Schedule, what: &str) -> Result<(), TestCaseError> {
    let rep = report(sc, sched);
    prop_assert!(
        rep.is_valid(),
        "{what}: {rep}plan:{}\nscenario: {sc:#?}",
        describe(sc, sched)
    );
    Ok(())
}

/// Applies `mv` to a copy of `sched` and checks that the cost changes by exactly its delta and
/// that the result passes the checker (items not yet planned listed as rejected).
fn realized(
    sc: &Scenario,
    sched: &Schedule,
    mv: &Move,
    what: &str,
) -> Result<Schedule, TestCaseError> {
    let mut after = sched.clone();
    let res = apply(sc, &mut after, mv, &mut Stn::default());
    prop_assert!(res.is_ok(), "{what}: apply failed with {res:?}: {mv:?}");
    let (before, now) = (sched.cost().0, after.cost().0);
    prop_assert!(
        close(now - before, mv.delta.0, 1e-9 * before.abs().max(1.0)),
        "{what}: predicted {} but cost went {before} → {now}\nbefore:{}\nafter:{}",
        mv.delta.0,
        describe(sc, sched),
        describe(sc, &after)
    );
    let mut judged = after.clone();
    for m in 0..sc.items.len() {
        if !judged.is_planned(m) && !judged.rejected.iter().any(|r| r.item == m) {
            judged.rejected.push(Rejection {
                item: m,
                reason: String::new(),
            });
        }
    }
    let rep = report(sc, &judged);
    let faults: Vec<_> = rep
        .violations
        .iter()
        .filter(|v| !(v.rule == Rule::Accounting && v.message.contains("only hard-window")))
        .collect();
    prop_assert!(
        faults.is_empty(),
        "{what}: {faults:?}\nafter:{}",
        describe(sc, &after)
    );
    Ok(after)
}

/// Builds a schedule item by item from the planner's own bids, checking every prediction.
fn predicted_is_realized(sc: &Scenario) -> Result<(), TestCaseError> {
    let mut sched = Schedule::empty(sc);
    refresh_all(sc, &mut sched, &mut Stn::default()).expect("empty plans");
    let mut ev = Evaluator::default();
    let mut ws = TransferScratch::default();
    let mut scratch = Vec::new();
    let nr = sc.robots.len();
    for (r, robot) in sc.robots.iter().enumerate() {
        for &m in &robot.carrying {
            let mv = carried_delivery_move(sc, &sched, r, m, &mut ev);
            apply(sc, &mut sched, &mv, &mut Stn::default()).expect("a Deliver adds no tie");
        }
    }
    let mut unplanned: Vec<ItemIdx> = Vec::new();
    let todo: Vec<ItemIdx> = (0..sc.items.len())
        .filter(|&m| !sched.is_planned(m))
        .collect();
    for m in todo {
        let best = (0..nr)
            .filter_map(|r| best_insertion(sc, &sched, r, m, &mut ev, &mut scratch).map(|i| (r, i)))
            .min_by(|a, b| a.1.delta.0.total_cmp(&b.1.delta.0));
        match best {
            Some((r, ins)) => {
                let mv = insertion_move(sc, &sched, r, m, &ins);
                sched = realized(sc, &sched, &mv, "insertion")?;
            }
            None => unplanned.push(m),
        }
        // Every transfer bid on the schedule so far; the best one is kept.
        let mut best: Option<Move> = None;
        for m2 in 0..sc.items.len() {
            for r in 0..nr {
                if custody(&sched.plans[r].actions, m2).is_none() {
                    continue;
                }
                for s in (0..nr).filter(|&s| s != r) {
                    if let Some(mv) =
                        best_transfer(sc, &sched, m2, r, s, &mut ev, &mut ws, Part::All)
                    {
                        prop_assert!(mv.delta.0 < 0.0, "a transfer bid must lower cost: {mv:?}");
                        realized(sc, &sched, &mv, "transfer")?;
                        if best.as_ref().is_none_or(|b| mv.delta < b.delta) {
                            best = Some(mv);
                        }
                    }
                }
            }
        }
        if let Some(mv) = best {
            sched = realized(sc, &sched, &mv, "best transfer")?;
        }
    }
    // Joint bids for what no robot could take alone.
    for &m in &unplanned {
        for r in 0..nr {
            for s in 0..nr {
                if let Some(mv) = best_joint(sc, &sched, m, r, s, &mut ev, &mut ws) {
                    realized(sc, &sched, &mv, "joint")?;
                }
            }
        }
    }
    Ok(())
}

/// The schedule an auction with transfers makes of every item but the last (plans tied by
/// hand-overs), and that last item; `None` without items, or when the last is aboard at the
/// start.
fn solved_but_last(sc: &Scenario) -> Option<(Schedule, ItemIdx)> {
    let m = sc.items.len().checked_sub(1)?;
    let mut sched = Schedule::empty(sc);
    let mut auction = Auction::new(AuctionOptions::default());
    refresh_all(sc, &mut sched, auction.stn()).expect("empty plans");
    let mut first: Vec<ItemIdx> = (0..m).collect();
    auction.run(sc, &mut sched, &mut first);
    (!sched.is_planned(m)).then_some((sched, m))
}

/// Every pair of positions an item's Retrieve and Deliver can be inserted at in `acts`.
fn position_pairs(acts: &[Action]) -> impl Iterator<Item = Insertion> + '_ {
    (fixed_prefix(acts)..acts.len() - 1).flat_map(move |i| {
        (i..acts.len() - 1).map(move |j| Insertion {
            delta: Cost::ZERO,
            after_pickup: i,
            after_deliver: j,
        })
    })
}

/// `best_insertion` against every position pair priced: the last item inserted into every
/// robot's plan of a schedule solved with transfers (so plans are tied by hand-overs and the
/// general insertion search with its lower bounds runs) for all the other items.
fn insertion_bounds_hold(sc: &Scenario) -> Result<(), TestCaseError> {
    let Some((sched, m)) = solved_but_last(sc) else {
        return Ok(());
    };
    let (pa, da) = item_actions(sc, m);
    let mut ev = Evaluator::default();
    let mut seq = Vec::new();
    for r in 0..sc.robots.len() {
        let fast = best_insertion(sc, &sched, r, m, &mut ev, &mut seq).map(|i| i.delta.0);
        let acts = &sched.plans[r].actions;
        let mut full: Option<f64> = None;
        if sc.items[m].size <= sc.robots[r].capacity {
            for ins in position_pairs(acts) {
                materialize(acts, &ins, pa, da, &mut seq);
                if !capacity_ok(sc, r, &seq) {
                    continue;
                }
                if let Some(c) = ev.delta(sc, &sched, &[(r, seq.as_slice())]) {
                    full = Some(full.map_or(c.0, |f: f64| f.min(c.0)));
                }
            }
        }
        let same = match (fast, full) {
            (None, None) => true,
            (Some(a), Some(b)) => close(a, b, 1e-9 * a.abs().max(1.0)),
            _ => false,
        };
        prop_assert!(
            same,
            "item {m} into robot {r} (linked: {}): with bounds {fast:?}, every pair {full:?}\nplan:{}",
            sched.plans[r].linked,
            describe(sc, &sched)
        );
    }
    Ok(())
}

/// On a schedule solved with transfers (plans tied by hand-overs), every insertion of the last
/// item into every robot's plan at every position pair, and every single action of it alone,
/// priced with the evaluator's shortcuts and with the general walk of the whole region: the
/// same cost (or both infeasible), with and without a hand-over wait bound.
fn shortcuts_match_the_region_walk(sc: &Scenario) -> Result<(), TestCaseError> {
    let Some((sched, m)) = solved_but_last(sc) else {
        return Ok(());
    };
    let (pa, da) = item_actions(sc, m);
    let mut seq = Vec::new();
    for wait in [None, Some(1.0)] {
        let mut fast = Evaluator::default();
        let mut plain = Evaluator::default();
        plain.set_plain(true);
        fast.max_handover_wait = wait;
        plain.max_handover_wait = wait;
        for r in 0..sc.robots.len() {
            let acts = &sched.plans[r].actions;
            for ins in position_pairs(acts) {
                materialize(acts, &ins, pa, da, &mut seq);
                let mut one = |seq: &[Action]| -> Result<(), TestCaseError> {
                    let a = fast.delta(sc, &sched, &[(r, seq)]).map(|c| c.0);
                    let b = plain.delta(sc, &sched, &[(r, seq)]).map(|c| c.0);
                    let same = match (a, b) {
                        (None, None) => true,
                        (Some(a), Some(b)) => close(a, b, 1e-9 * b.abs().max(1.0)),
                        _ => false,
                    };
                    prop_assert!(
                        same,
                        "robot {r} (linked: {}), wait bound {wait:?}: shortcut {a:?}, region walk \
                             {b:?}\nsequence: {seq:?}\nplan:{}",
                        sched.plans[r].linked,
                        describe(sc, &sched)
                    );
                    Ok(())
                };
                one(&seq)?;
                // The Deliver alone (as for an item aboard).
                if ins.after_pickup == ins.after_deliver {
                    let mut only_d = acts.to_vec();
                    only_d.insert(ins.after_deliver + 1, da);
                    one(&only_d)?;
                }
            }
        }
    }
    Ok(())
}

/// On the schedule `solve` makes (with and without transfers), every transfer bid of every
/// class and every joint bid is as good with the search's lower bounds as with every candidate
/// priced, and an item whose holder side is hopeless has no bid at all.
fn bounds_skip_nothing_better(sc: &Scenario) -> Result<(), TestCaseError> {
    let nr = sc.robots.len();
    let mut ev = Evaluator::default();
    let (mut fast, mut full) = (TransferScratch::default(), TransferScratch::default());
    full.set_exhaustive(true);
    let same = |a: &Option<Move>, b: &Option<Move>| match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => close(a.delta.0, b.delta.0, 1e-9 * a.delta.0.abs().max(1.0)),
        _ => false,
    };
    for opts in [AuctionOptions::default(), no_transfers()] {
        let (sched, _) = solve(sc, opts);
        for m in 0..sc.items.len() {
            for r in 0..nr {
                if custody(&sched.plans[r].actions, m).is_none() {
                    continue;
                }
                let hopeless =
                    holder_side(sc, &sched, m, r, &mut ev).is_some_and(|h| h.hopeless(sc, &sched));
                for s in (0..nr).filter(|&s| s != r) {
                    for part in [Part::All, Part::Head, Part::Tail] {
                        let a = best_transfer(sc, &sched, m, r, s, &mut ev, &mut fast, part);
                        let b = best_transfer(sc, &sched, m, r, s, &mut ev, &mut full, part);
                        prop_assert!(
                            same(&a, &b),
                            "item {m} from robot {r} to {s} ({part:?}): with bounds {:?}, \
                             every candidate {:?}\nplan:{}",
                            a.map(|mv| mv.delta.0),
                            b.map(|mv| mv.delta.0),
                            describe(sc, &sched)
                        );
                        prop_assert!(
                            !hopeless || b.is_none(),
                            "item {m} of robot {r} is hopeless, yet robot {s} has a {:?} bid",
                            b.map(|mv| mv.delta.0)
                        );
                    }
                }
            }
            if sched.is_planned(m) {
                continue;
            }
            for r in 0..nr {
                for s in 0..nr {
                    let a = best_joint(sc, &sched, m, r, s, &mut ev, &mut fast);
                    let b = best_joint(sc, &sched, m, r, s, &mut ev, &mut full);
                    prop_assert!(
                        same(&a, &b),
                        "joint bid for item {m} by {r} and {s}: with bounds {:?}, every \
                         candidate {:?}\nplan:{}",
                        a.map(|mv| mv.delta.0),
                        b.map(|mv| mv.delta.0),
                        describe(sc, &sched)
                    );
                }
            }
        }
    }
    Ok(())
}

fn with_cache(cache: bool) -> AuctionOptions {
    AuctionOptions {
        cache,
        ..AuctionOptions::default()
    }
}

/// The items in the order an online planner meets them in the tests that place one request at
/// a time: those aboard first, then the rest in index order.
fn online_order(sc: &Scenario) -> Vec<ItemIdx> {
    let aboard: Vec<ItemIdx> = sc.robots.iter().flat_map(|r| r.carrying.clone()).collect();
    let mut order = aboard.clone();
    order.extend((0..sc.items.len()).filter(|m| !aboard.contains(m)));
    order
}

/// An action's kind, item and place.
type ActionShape = (ActionKind, Option<ItemIdx>, Option<NodeId>);

/// Each plan's actions as kind, item and place: what two runs that must agree are compared on.
fn plan_shapes(s: &Schedule) -> Vec<Vec<ActionShape>> {
    s.plans
        .iter()
        .map(|p| p.actions.iter().map(|a| (a.kind, a.item, a.loc)).collect())
        .collect()
}

proptest! {
    #![proptest_config(common::proptest_config(CASES))]

    #[test]
    fn solved_plans_pass_the_checker(sc in scenarios(GenOpts::default())) {
        let (with, _) = solve(&sc, AuctionOptions::default());
        valid(&sc, &with, "with transfers")?;
        let (without, _) = solve(&sc, no_transfers());
        valid(&sc, &without, "without transfers")?;
    }

    #[test]
    fn hard_windows_are_never_missed(sc in scenarios(GenOpts {
        windows: Windows::Hard,
        ..GenOpts::default()
    })) {
        for opts in [AuctionOptions::default(), no_transfers()] {
            let (sched, _) = solve(&sc, opts);
            let rep = report(&sc, &sched);
            prop_assert_eq!(rep.summary.lateness, 0.0, "{}", describe(&sc, &sched));
            prop_assert_eq!(rep.summary.late_items, 0);
            prop_assert!(
                rep.of_rule(Rule::Window).next().is_none(),
                "{rep}plan:{}",
                describe(&sc, &sched)
            );
        }
    }

    #[test]
    fn only_hard_items_are_rejected(sc in scenarios(GenOpts::default())) {
        for opts in [AuctionOptions::default(), no_transfers()] {
            let (sched, _) = solve(&sc, opts);
            for rej in &sched.rejected {
                prop_assert_eq!(
                    sc.window_kind(rej.item),
                    WindowKind::Hard,
                    "soft item {} rejected: {}",
                    &sc.items[rej.item].id,
                    &rej.reason
                );
                prop_assert!(!rej.reason.is_empty());
                prop_assert!(!sched.is_planned(rej.item));
            }
            // Every item is planned or rejected, once.
            let planned = (0..sc.items.len()).filter(|&m| sched.is_planned(m)).count();
            prop_assert_eq!(planned + sched.rejected.len(), sc.items.len());
            let rep = report(&sc, &sched);
            prop_assert!(rep.of_rule(Rule::Window).next().is_none(), "{}", rep);
        }
    }

    #[test]
    fn planner_cost_is_the_checkers(sc in scenarios(GenOpts::default())) {
        for opts in [AuctionOptions::default(), no_transfers()] {
            let (sched, _) = solve(&sc, opts);
            let rep = report(&sc, &sched);
            let file = plan_file(&sc, &sched);
            let (own, written, checked) = (sched.cost().0, file.summary.cost, rep.summary.cost);
            prop_assert!(
                close(own, checked, 1e-9) && close(written, checked, 1e-9),
                "Schedule::cost {own}, plan file {written}, checker {checked}; plan:{}",
                describe(&sc, &sched)
            );
            let (f, c) = (&file.summary, &rep.summary);
            prop_assert!(close(f.distance, c.distance, 1e-9) && close(f.lateness, c.lateness, 1e-9));
            prop_assert_eq!(
                (f.late_items, f.transfers, f.delivered, f.rejected, f.robots_used),
                (c.late_items, c.transfers, c.delivered, c.rejected, c.robots_used)
            );
        }
    }

    #[test]
    fn transfer_rounds_never_raise_cost(sc in scenarios(GenOpts::default())) {
        let (mut sched, _) = solve(&sc, no_transfers());
        let before = sched.cost().0;
        let before_plan = describe(&sc, &sched);
        let mut auction = Auction::new(AuctionOptions::default());
        let rejected = auction.run(&sc, &mut sched, &mut vec![]);
        prop_assert!(rejected.is_empty());
        let after = sched.cost().0;
        prop_assert!(
            after <= before + 1e-9 * before.abs().max(1.0),
            "cost rose from {before} to {after} ({} transfers applied)\nbefore:{before_plan}\nafter:{}",
            auction.stats.transfers,
            describe(&sc, &sched)
        );
        valid(&sc, &sched, "after transfer rounds")?;
        let checked = report(&sc, &sched).summary.cost;
        prop_assert!(close(after, checked, 1e-9), "planner {after}, checker {checked}");
    }

    #[test]
    fn tied_components_are_each_seeds_component(sc in scenarios(GenOpts::busy()), pick in any::<u64>()) {
        let (sched, _) = solve(&sc, AuctionOptions::default());
        let n = sched.plans.len();
        let seeds: Vec<usize> = (0..n).filter(|r| pick >> (r % 64) & 1 == 1).collect();
        let mut expected = Vec::new();
        for &r in &seeds {
            component(&sched, r, &mut expected);
        }
        expected.sort_unstable();
        prop_assert_eq!(components(&sched, &seeds), expected);
        let all: Vec<usize> = (0..n).collect();
        prop_assert_eq!(components(&sched, &all), all);
    }

    #[test]
    fn cache_changes_nothing(sc in scenarios(GenOpts::default())) {
        let (on, _) = solve(&sc, with_cache(true));
        let (off, stats_off) = solve(&sc, with_cache(false));
        prop_assert!(
            close(on.cost().0, off.cost().0, 1e-9),
            "cache on {} vs off {}\non:{}\noff:{}",
            on.cost().0,
            off.cost().0,
            describe(&sc, &on),
            describe(&sc, &off)
        );
        prop_assert_eq!(stats_off.cache_hits, 0);
        prop_assert_eq!(on.rejected.len(), off.rejected.len());
    }

    #[test]
    fn predicted_cost_changes_are_realized(sc in scenarios(GenOpts::default())) {
        predicted_is_realized(&sc)?;
    }

    #[test]
    fn transfer_bounds_skip_nothing_better(sc in scenarios(GenOpts::default())) {
        bounds_skip_nothing_better(&sc)?;
    }

    #[test]
    fn transfer_bounds_skip_nothing_better_when_busy(sc in scenarios(GenOpts::busy())) {
        bounds_skip_nothing_better(&sc)?;
    }

    #[test]
    fn insertion_bounds_skip_nothing_better(sc in scenarios(GenOpts::busy())) {
        insertion_bounds_hold(&sc)?;
    }

    #[test]
    fn evaluator_shortcuts_match_the_region_walk(sc in scenarios(GenOpts::busy())) {
        shortcuts_match_the_region_walk(&sc)?;
    }

    #[test]
    fn busy_schedules_are_valid_and_priced_right(sc in scenarios(GenOpts::busy())) {
        let (sched, _) = solve(&sc, AuctionOptions::default());
        valid(&sc, &sched, "busy")?;
        let checked = report(&sc, &sched).summary.cost;
        prop_assert!(close(sched.cost().0, checked, 1e-9), "planner {}, checker {checked}", sched.cost().0);
        predicted_is_realized(&sc)?;
    }

    #[test]
    fn cache_kept_across_calls_changes_nothing(sc in scenarios(GenOpts::busy())) {
        // Items arriving in two batches, one auction object for both (as an online planner
        // keeps it), with and without its bid cache. Items aboard at the start come first.
        let aboard: Vec<ItemIdx> = sc.robots.iter().flat_map(|r| r.carrying.clone()).collect();
        let half = sc.items.len() / 2;
        let first: Vec<ItemIdx> =
            (0..sc.items.len()).filter(|m| *m < half || aboard.contains(m)).collect();
        let second: Vec<ItemIdx> =
            (0..sc.items.len()).filter(|m| !first.contains(m)).collect();
        let mut costs = Vec::new();
        for cache in [true, false] {
            let mut sched = Schedule::empty(&sc);
            let mut auction = Auction::new(with_cache(cache));
            refresh_all(&sc, &mut sched, auction.stn()).expect("empty plans");
            auction.run(&sc, &mut sched, &mut first.clone());
            auction.run(&sc, &mut sched, &mut second.clone());
            valid(&sc, &sched, "two batches")?;
            costs.push(sched.cost().0);
        }
        prop_assert!(close(costs[0], costs[1], 1e-9), "cache on {} vs off {}", costs[0], costs[1]);
    }

    #[test]
    fn cache_changes_nothing_under_the_servers_rules(
        sc in scenarios(GenOpts::busy()),
        budget in 1u64..120,
    ) {
        // The fleet server's rules: one run per request, transfers only among the robots the
        // request touched, a budget on the transfer bids looked at (small here, so that it
        // cuts rounds short), and at most two plans tied together. Items aboard come first.
        let order = online_order(&sc);
        let mut plans = Vec::new();
        for cache in [true, false] {
            let mut sched = Schedule::empty(&sc);
            let mut auction = Auction::new(with_cache(cache));
            auction.scope = baton::auction::TransferScope::Touched;
            auction.transfer_budget = Some(budget);
            auction.max_tied = Some(2);
            refresh_all(&sc, &mut sched, auction.stn()).expect("empty plans");
            for &m in &order {
                auction.run(&sc, &mut sched, &mut vec![m]);
            }
            valid(&sc, &sched, "one request at a time")?;
            plans.push(sched);
        }
        let kinds = |s: &Schedule| -> Vec<Vec<_>> {
            s.plans.iter().map(|p| p.actions.iter().map(|a| (a.kind, a.item)).collect()).collect()
        };
        prop_assert!(
            kinds(&plans[0]) == kinds(&plans[1]),
            "cache on:{}\noff:{}",
            describe(&sc, &plans[0]),
            describe(&sc, &plans[1])
        );
    }

    #[test]
    fn the_plan_index_changes_no_bid(
        sc in scenarios(GenOpts::busy()),
        touched in any::<bool>(),
        transfers in any::<bool>(),
        waits in any::<bool>(),
    ) {
        // One request at a time (each item placed before the next comes, as online), with the
        // transfer round asking the robots the plan index finds near each item and the
        // insertion bids asked cheapest floor first, or every robot for both. Same plans.
        // Items aboard come first. With `waits`, every other robot waits at its Start until
        // the next request comes, as a robot that reported idle would: its plan changes under
        // the kept bids, and transfer bids that now pay compete with the request's insertions
        // in its first round (where a transfer won first may take an insertion bid's plan).
        let order = online_order(&sc);
        let mut runs = Vec::new();
        for scan_all in [false, true] {
            let mut sched = Schedule::empty(&sc);
            let opts = if transfers { AuctionOptions::default() } else { no_transfers() };
            let mut auction = Auction::new(opts);
            auction.scan_all_pairs = scan_all;
            if touched {
                auction.scope = baton::auction::TransferScope::Touched;
            }
            refresh_all(&sc, &mut sched, auction.stn()).expect("empty plans");
            for &m in &order {
                if waits {
                    even_robots_wait_until(&mut sched, sc.items[m].release);
                    refresh_all(&sc, &mut sched, auction.stn()).expect("no new ties");
                }
                auction.run(&sc, &mut sched, &mut vec![m]);
            }
            // The robots' Starts are no longer the scenario's when they waited.
            if !waits {
                valid(&sc, &sched, "one request at a time")?;
            }
            runs.push((sched, auction.stats));
        }
        prop_assert!(
            plan_shapes(&runs[0].0) == plan_shapes(&runs[1].0),
            "index:{}\nevery robot:{}",
            describe(&sc, &runs[0].0),
            describe(&sc, &runs[1].0)
        );
        // The same transfer bids looked at and computed, the same rounds and winners; the
        // nearest-first insertion bids ask fewer robots (the cache counters differ).
        let (a, b) = (runs[0].1, runs[1].1);
        prop_assert_eq!(
            (rounds_and_moves(&a), a.transfer_parts),
            (rounds_and_moves(&b), b.transfer_parts)
        );
    }

    #[test]
    fn the_cache_changes_no_bid_as_robots_progress(
        sc in scenarios(GenOpts::busy()),
        touched in any::<bool>(),
        max_tied in proptest::option::of(2usize..=3),
    ) {
        // One request at a time, every 2 time units, the robots' progress reported before
        // each: half of them drive their first leg on schedule (their Starts move, their plan
        // tails do not, so the tail parts of transfer bids stay cached), the others stand still
        // and fall late or stray off their legs; now and then a robot with nothing to do goes
        // out of service and comes back two requests later, its plan untouched, and an item
        // handed over is cancelled (which can shrink the tie group of a robot whose plan it
        // leaves alone). With the transfer scope or not, with no bound on tied groups or a
        // bound of 2 or 3. Cache on and off: the same plans, the same moves applied.
        let order = online_order(&sc);
        let mut runs = Vec::new();
        for cache in [true, false] {
            let mut sched = Schedule::empty(&sc);
            let mut auction = Auction::new(with_cache(cache));
            if touched {
                auction.scope = baton::auction::TransferScope::Touched;
            }
            auction.max_tied = max_tied;
            refresh_all(&sc, &mut sched, auction.stn()).expect("empty plans");
            for (i, &m) in order.iter().enumerate() {
                // A request every 2 time units (or at its release, if later).
                let now = Time(sc.items[m].release.0.max(2.0 * (i + 1) as f64));
                robots_progress_to(&sc, &mut sched, now);
                if i % 4 == 1 {
                    if let Some(p) = sched.plans.iter_mut().find(|p| p.active && !p.is_used()) {
                        p.active = false;
                    }
                } else if i % 4 == 3 {
                    sched.plans.iter_mut().for_each(|p| p.active = true);
                }
                if i % 5 == 4 {
                    cancel_a_handed_over_item(&sc, &mut sched, auction.stn());
                }
                refresh_all(&sc, &mut sched, auction.stn()).expect("no new ties");
                auction.run(&sc, &mut sched, &mut vec![m]);
            }
            runs.push((sched, auction.stats));
        }
        prop_assert!(
            plan_shapes(&runs[0].0) == plan_shapes(&runs[1].0),
            "cache on:{}\noff:{}",
            describe(&sc, &runs[0].0),
            describe(&sc, &runs[1].0)
        );
        let (a, b) = (runs[0].1, runs[1].1);
        prop_assert_eq!(rounds_and_moves(&a), rounds_and_moves(&b));
    }

    #[test]
    fn no_empty_relay_remains(sc in scenarios(GenOpts::busy())) {
        // Offline and one request at a time: no robot hands an item on where it received it
        // without moving it or waiting with it, unless handing it over directly does not time
        // or costs more (the auction collapses every other such relay).
        let (offline, _) = solve(&sc, AuctionOptions::default());
        let mut sched = Schedule::empty(&sc);
        let mut auction = Auction::new(AuctionOptions::default());
        refresh_all(&sc, &mut sched, auction.stn()).expect("empty plans");
        let order = online_order(&sc);
        for &m in &order {
            auction.run(&sc, &mut sched, &mut vec![m]);
        }
        for (what, s) in [("offline", &offline), ("online", &sched)] {
            valid(&sc, s, what)?;
            // Every relay left is one whose collapse does not time, misses a hard bound or
            // costs more (tried on a copy): none a collapse would improve.
            for relay in baton::relay::empty_relays(s) {
                let mut copy = s.clone();
                let got = baton::relay::collapse(&sc, &mut copy, relay, &mut Stn::default());
                prop_assert!(
                    got != baton::relay::Collapse::Done && got != baton::relay::Collapse::Inconsistent,
                    "{what}: {relay:?} collapses ({got:?}) in {}",
                    describe(&sc, s)
                );
                prop_assert_eq!(describe(&sc, &copy), describe(&sc, s), "a refused collapse changed the plan");
            }
        }
    }

    #[test]
    fn bounds_on_ties_and_hand_over_waits_hold(
        sc in scenarios(GenOpts { windows: Windows::Soft, ..GenOpts::busy() })
    ) {
        // Soft windows: no joint bids and no hard-window exemption, so both bounds hold for
        // every hand-over the auction plans.
        let mut auction = Auction::new(AuctionOptions::default());
        auction.max_tied = Some(2);
        auction.max_handover_wait = Some(baton::units::Time(1.0));
        let mut sched = Schedule::empty(&sc);
        refresh_all(&sc, &mut sched, &mut Stn::default()).unwrap();
        let mut pending: Vec<ItemIdx> = (0..sc.items.len()).collect();
        let rejected = auction.run(&sc, &mut sched, &mut pending);
        prop_assert!(rejected.is_empty());
        valid(&sc, &sched, "with bounds on ties and waits")?;
        let (group, size) = baton::auction::tie_groups(&sched);
        for &g in &group {
            prop_assert!(size[g] <= 2, "a group of {} robots in {}", size[g], describe(&sc, &sched));
        }
        for (r, j, wait) in handover_waits(&sc, &sched) {
            prop_assert!(
                wait <= 1.0 + 1e-6,
                "robot {r} waits {wait} at action {j} in {}",
                describe(&sc, &sched)
            );
        }
    }

    #[test]
    fn action_ids_are_unique(sc in scenarios(GenOpts::default())) {
        for opts in [AuctionOptions::default(), no_transfers()] {
            let (sched, _) = solve(&sc, opts);
            let mut seen = HashSet::new();
            for a in sched.plans.iter().flat_map(|p| &p.actions) {
                prop_assert!(a.id != 0, "unassigned id in {}", describe(&sc, &sched));
                prop_assert!(seen.insert(a.id), "id {} twice in {}", a.id, describe(&sc, &sched));
            }
        }
    }
}

proptest! {
    #![proptest_config(common::proptest_config(MEDIUM_CASES))]

    /// Larger fleets on the same small maps (up to 8 robots, 8–20 items, cheap transfers), so
    /// hand-over chains link three or more robots.
    #[test]
    fn medium_fleets(sc in scenarios(GenOpts {
        max_robots: 8,
        min_items: 8,
        max_items: 20,
        ..GenOpts::busy()
    })) {
        let (sched, _) = solve(&sc, AuctionOptions::default());
        valid(&sc, &sched, "medium")?;
        let checked = report(&sc, &sched).summary.cost;
        prop_assert!(close(sched.cost().0, checked, 1e-9), "planner {}, checker {checked}", sched.cost().0);
        let (off, _) = solve(&sc, with_cache(false));
        prop_assert!(
            close(off.cost().0, sched.cost().0, 1e-9),
            "cache on {} vs off {}",
            sched.cost().0,
            off.cost().0
        );
        predicted_is_realized(&sc)?;
    }
}

/// The case the bounds property found once (with a relay's drop gains used as bounds, and r's
/// action after a relay's acquisition taken to get earlier by at most what r saves): robot r0
/// hands m3, m0 and m5 to r2, and dropping r2's acquisition of m3 lets r0 go sooner and r2's
/// later receives from r0 with it. Every bid found with the bounds is the one found by pricing
/// every candidate.
#[test]
fn bounds_hold_when_a_relay_partner_goes_sooner() {
    use common::{item, robot, ItemExt, RobotExt, ScenarioBuilder};
    let sc = ScenarioBuilder::grid(1, 6)
        .params(|p| {
            p.k_late = 11.0;
            p.distance_cost = 1.5;
            p.transfer_cost = 0.0;
            p.retrieve_duration = baton::units::Time(0.5);
        })
        .robot(robot("r0", 3).cap(2).moving_at(0.5).holding(0))
        .robot(robot("r1", 10).cap(1).moving_at(1.5))
        .robot(robot("r2", 8).cap(3).moving_at(1.5))
        .item(item("m0", 0, 10, 0.0, 200.0))
        .item(baton::model::Item {
            pickup_duration: Some(baton::units::Time(1.0)),
            ..item("m1", 12, 12, 4.0, 5.0).sized(2).soft()
        })
        .item(baton::model::Item {
            pickup_duration: Some(baton::units::Time(0.0)),
            ..item("m2", 0, 3, 12.0, 14.5).hard()
        })
        .item(item("m3", 7, 0, 0.0, 0.0))
        .item(item("m4", 10, 4, 2.5, 5.0))
        .item(item("m5", 6, 0, 0.5, 10.5))
        .build();
    let (sched, _) = solve(&sc, AuctionOptions::default());
    assert!(
        common::transfer_count(&sched) > 0,
        "the case is about relays: {}",
        describe(&sc, &sched)
    );
    bounds_skip_nothing_better(&sc).unwrap();
}
