//! The transfer search's lower bounds, one at a time (docs/transfer-bounds.md): on random small
//! scenarios, every transfer bid (each class) and every joint bid is the same with any single
//! bound switched off as with all on, and the same with all on as with every candidate priced.
//! A bound that skipped a better candidate shows up as the one whose switching off finds it,
//! and the failure names it.

mod common;

use baton::auction::{solve, Auction, AuctionOptions};
use baton::delta::Evaluator;
use baton::model::{ItemIdx, Scenario, WindowKind};
use baton::moves::{custody, Move};
use baton::schedule::Schedule;
use baton::stn::refresh_all;
use baton::transfer::{best_joint, best_transfer, Bound, BoundSet, Part, TransferScratch};
use common::{close, describe, no_transfers, scenarios, GenOpts};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Cases per property (each prices every bid 17 times), or `PROPTEST_CASES` when set.
fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1024);
    ProptestConfig {
        cases,
        max_shrink_iters: 2_000,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// One scratch per bound set: all on, each bound alone off, all off (exhaustive).
struct Searches {
    all: TransferScratch,
    without: Vec<(Bound, TransferScratch)>,
    none: TransferScratch,
}

impl Searches {
    fn new() -> Self {
        let with = |set: BoundSet| {
            let mut ws = TransferScratch::default();
            ws.set_bounds(set);
            ws
        };
        let mut none = TransferScratch::default();
        none.set_exhaustive(true);
        Searches {
            all: with(BoundSet::ALL),
            without: Bound::ALL
                .iter()
                .map(|&b| (b, with(BoundSet::ALL.without(b))))
                .collect(),
            none,
        }
    }

    /// Runs `bid` with every bound set and fails naming the bounds whose switching off alone
    /// changes the result of the search with every bound on (an unsound term shows up with
    /// the `Candidate` comparison it feeds, which is off with it), or "the bounds together"
    /// when only pricing every candidate does.
    fn agree(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        what: &str,
        mut bid: impl FnMut(&mut TransferScratch) -> Option<Move>,
    ) -> Result<(), TestCaseError> {
        let reference = bid(&mut self.all);
        let mut differ = Vec::new();
        for (b, ws) in &mut self.without {
            let got = bid(ws);
            if !same(&reference, &got) {
                differ.push(format!("{b:?} off: {:?}", cost(&got)));
            }
        }
        prop_assert!(
            differ.is_empty(),
            "{what}: a bound skips a better candidate: all bounds {:?}, {}\nplan:{}",
            cost(&reference),
            differ.join(", "),
            describe(sc, sched)
        );
        let full = bid(&mut self.none);
        prop_assert!(
            same(&reference, &full),
            "{what}: the bounds together skip a better candidate: all bounds {:?}, every \
             candidate {:?}\nplan:{}",
            cost(&reference),
            cost(&full),
            describe(sc, sched)
        );
        Ok(())
    }
}

fn cost(mv: &Option<Move>) -> Option<f64> {
    mv.as_ref().map(|mv| mv.delta.0)
}

fn same(a: &Option<Move>, b: &Option<Move>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => close(a.delta.0, b.delta.0, 1e-9 * a.delta.0.abs().max(1.0)),
        _ => false,
    }
}

/// On the schedules `solve` makes (with and without transfers), every bid agrees under every
/// bound set of [`Searches`].
fn each_bound_alone_skips_nothing_better(sc: &Scenario) -> Result<(), TestCaseError> {
    let nr = sc.robots.len();
    let mut ev = Evaluator::default();
    let mut searches = Searches::new();
    for opts in [AuctionOptions::default(), no_transfers()] {
        let (sched, _) = solve(sc, opts);
        for m in 0..sc.items.len() {
            for r in 0..nr {
                if custody(&sched.plans[r].actions, m).is_none() {
                    continue;
                }
                for s in (0..nr).filter(|&s| s != r) {
                    for part in [Part::All, Part::Head, Part::Tail] {
                        let what = format!("item {m} from robot {r} to {s} ({part:?})");
                        searches.agree(sc, &sched, &what, |ws| {
                            best_transfer(sc, &sched, m, r, s, &mut ev, ws, part)
                        })?;
                    }
                }
            }
            if sched.is_planned(m) {
                continue;
            }
            for r in 0..nr {
                for s in 0..nr {
                    let what = format!("joint bid for item {m} by {r} and {s}");
                    searches.agree(sc, &sched, &what, |ws| {
                        best_joint(sc, &sched, m, r, s, &mut ev, ws)
                    })?;
                }
            }
        }
    }
    // The auction leaves unplaced only items no joint bid serves, so the bids above are
    // mostly none whatever the bounds. Genuine joint bids: each of the first hard items, left
    // out of a plan of all the others.
    let hard = (0..sc.items.len()).filter(|&m| sc.window_kind(m) == WindowKind::Hard);
    for m in hard.take(2) {
        let sched = planned_without(sc, m);
        for r in 0..nr {
            for s in 0..nr {
                let what = format!("joint bid for item {m} (left out) by {r} and {s}");
                searches.agree(sc, &sched, &what, |ws| {
                    best_joint(sc, &sched, m, r, s, &mut ev, ws)
                })?;
            }
        }
    }
    Ok(())
}

/// Every item of `sc` but `m`, planned by insertion alone.
fn planned_without(sc: &Scenario, m: ItemIdx) -> Schedule {
    let mut sched = Schedule::empty(sc);
    let mut auction = Auction::new(no_transfers());
    refresh_all(sc, &mut sched, auction.stn()).expect("empty plans have no cycles");
    let mut pending: Vec<ItemIdx> = (0..sc.items.len()).filter(|&x| x != m).collect();
    auction.run(sc, &mut sched, &mut pending);
    sched
}

proptest! {
    #![proptest_config(config())]

    /// docs/transfer-bounds.md: the guard of every row.
    #[test]
    fn no_single_bound_changes_the_best_transfer(sc in scenarios(GenOpts::default())) {
        each_bound_alone_skips_nothing_better(&sc)?;
    }

    /// The same on busier scenarios (more items per robot, so more late deliveries and ties).
    #[test]
    fn no_single_bound_changes_the_best_transfer_when_busy(sc in scenarios(GenOpts::busy())) {
        each_bound_alone_skips_nothing_better(&sc)?;
    }
}
