//! The bid book's invariant ([`BidBook`]), checked step by step and after real runs.

use super::*;
use crate::auction::cache::PartBid;
use crate::auction::{Auction, AuctionOptions};
use crate::map::{GridMap, NodeId};
use crate::model::{Item, Params, Robot, Scenario};
use crate::stn::{refresh_all, Stn};
use crate::units::{Dist, Time};

/// A 20 × 20 grid, four robots at its corners and items across it, so that transfers pay.
fn scenario() -> Scenario {
    let w = 20;
    let at = |x: u32, y: u32| y * (w + 1) + x;
    let robot = |id: &str, start| Robot {
        id: id.into(),
        start,
        end: None,
        capacity: 2,
        speed: 1.0,
        budget: Dist(1e9),
        available_from: Time::ZERO,
        end_latest: None,
        carrying: Vec::new(),
        zone: None,
    };
    let item = |id: &str, pickup, dropoff| Item::new(id, pickup, dropoff, Time::ZERO, Time(60.0));
    Scenario {
        map: Arc::new(GridMap::new(w, w, 1.0)),
        transfer_points: None,
        stations: Vec::new(),
        params: Params::default(),
        robots: vec![
            robot("a", at(0, 0)),
            robot("b", at(20, 0)),
            robot("c", at(0, 20)),
            robot("d", at(20, 20)),
        ],
        items: vec![
            item("m0", at(1, 0), at(19, 1)),
            item("m1", at(0, 2), at(2, 19)),
            item("m2", at(19, 20), at(1, 19)),
            item("m3", at(20, 18), at(18, 2)),
            item("m4", at(10, 10), at(10, 0)),
        ],
    }
}

/// The empty schedule of `sc`, refreshed.
fn empty(sc: &Scenario) -> Schedule {
    let mut sched = Schedule::empty(sc);
    refresh_all(sc, &mut sched, &mut Stn::default()).unwrap();
    sched
}

/// An auction (on one thread) that planned every item of `sc`, and its schedule.
fn planned(sc: &Scenario) -> (Auction, Schedule) {
    let mut sched = empty(sc);
    let mut auction = Auction::new(AuctionOptions {
        parallel: false,
        ..AuctionOptions::default()
    });
    let mut pending: Vec<ItemIdx> = (0..sc.items.len()).collect();
    assert!(auction.run(sc, &mut sched, &mut pending).is_empty());
    (auction, sched)
}

/// A job of robot `s` for item 0 held by robot 0 whose head and tail parts read exactly
/// `reads`.
fn job(s: RobotIdx, reads: [&[RobotIdx]; 2]) -> TransferJob {
    let part = |robots: &[RobotIdx]| {
        Some(PartBid {
            bid: None,
            reads: robots.iter().copied().collect(),
        })
    };
    let mut job = TransferJob::new(0, s);
    job.parts.0 = reads.map(part);
    job
}

/// Asserts the invariant's points 2 and 3 on `book` for `sched`.
fn assert_invariant(book: &BidBook, sched: &Schedule) {
    let keys: Vec<u64> = book.custody.iter().map(|c| key(c.item, c.holder)).collect();
    let mut last = None;
    for b in &book.blocks {
        let pos = keys.iter().position(|&k| k == b.key);
        assert!(pos.is_some(), "a block of an item not in custody");
        assert!(pos > last, "blocks out of custody order or repeated");
        last = pos;
        assert!(b.holder < book.round_holders.len());
        let mut robots: Vec<RobotIdx> = b.jobs.iter().map(|j| j.s).collect();
        robots.sort_unstable();
        robots.dedup();
        assert_eq!(robots.len(), b.jobs.len(), "two jobs of one joining robot");
        for j in &b.jobs {
            assert_eq!(key(key_item(b.key), j.r), b.key);
            assert_eq!(j.missing(), 0, "both parts computed");
        }
    }
    assert!(book.old_blocks.is_empty());
    if !book.seen.is_empty() {
        assert_eq!(book.seen.len(), sched.plans.len());
    }
}

#[test]
fn resume_carries_only_a_complete_record_and_marks_what_moved() {
    let sc = scenario();
    let mut sched = empty(&sc);
    let mut book = BidBook::default();
    let mut changed = vec![false; 4];
    assert!(
        !book.resume(&sched, true, &mut changed),
        "nothing recorded yet"
    );
    book.begin_round(&sc, &sched, None, &mut Moved::default());
    book.end_blocks();
    assert!(book.resume(&sched, true, &mut changed));
    assert_eq!(changed, [false; 4]);
    sched.plans[1].version += 1;
    assert!(book.resume(&sched, true, &mut changed));
    assert_eq!(changed, [false, true, false, false]);
    assert!(
        !book.resume(&sched, false, &mut changed),
        "other rules: not carried"
    );
    assert!(book.seen.is_empty() && book.blocks.is_empty());
}

#[test]
fn begin_round_sees_moved_plans_and_moved_tails_apart() {
    let sc = scenario();
    let mut sched = empty(&sc);
    let mut book = BidBook::default();
    let mut moved = Moved::default();
    book.begin_round(&sc, &sched, None, &mut moved);
    for k in PartKind::BOTH {
        assert!(
            (0..3).all(|x| moved.has(k, x)),
            "no record: everything moved"
        );
    }
    assert_eq!(
        moved.grown.list(),
        [0, 1, 2, 3],
        "no record: every robot grew"
    );
    sched.plans[0].version += 1;
    sched.plans[2].tail_version += 1;
    // Robot 3's route changed.
    sched.plans[3].version += 1;
    sched.plans[3].route_version += 1;
    book.begin_round(&sc, &sched, None, &mut moved);
    let which = |moved: &Moved, k| (0..4).filter(|&x| moved.has(k, x)).collect::<Vec<_>>();
    assert_eq!(which(&moved, PartKind::Head), [0, 3]);
    assert_eq!(which(&moved, PartKind::Tail), [2]);
    assert_eq!(
        moved.grown.list(),
        [3],
        "same route and Start: no new reach"
    );
    assert_eq!(moved.changed.list(), [0, 2, 3]);
    assert!(moved.grown.has(3) && !moved.grown.has(0) && !moved.grown.has(2));
    book.begin_round(&sc, &sched, None, &mut moved);
    for k in PartKind::BOTH {
        assert!(which(&moved, k).is_empty(), "recorded again");
    }
    assert!(moved.grown.list().is_empty());
    // A robot taken out of service and put back, its version unmoved, grew.
    sched.plans[1].active = false;
    book.begin_round(&sc, &sched, None, &mut moved);
    assert!(
        moved.grown.list().is_empty(),
        "out of service: nothing new to look at"
    );
    sched.plans[1].active = true;
    book.begin_round(&sc, &sched, None, &mut moved);
    assert_eq!(moved.grown.list(), [1], "back in service");
    assert_eq!(moved.changed.list(), [1]);
    assert!(moved.relocated.has(1));
}

#[test]
fn under_the_tie_bound_a_robot_whose_group_shrank_changed() {
    use crate::auction::filters::TieGroups;
    use crate::schedule::ActionKind;
    let sc = scenario();
    let mut sched = empty(&sc);
    // Hand-overs 0 → 1 and 1 → 2 tie robots 0, 1 and 2 into one group of 3.
    let tie = |sched: &mut Schedule, from: RobotIdx, to: RobotIdx| {
        for (x, kind, partner) in [
            (from, ActionKind::TransferSend, to),
            (to, ActionKind::TransferReceive, from),
        ] {
            let plan = &mut sched.plans[x];
            let mut half = plan.actions[0];
            half.kind = kind;
            half.partner = Some(partner);
            plan.actions.insert(1, half);
            plan.version += 1;
        }
    };
    tie(&mut sched, 0, 1);
    tie(&mut sched, 1, 2);
    let mut book = BidBook::default();
    let mut moved = Moved::default();
    book.begin_round(&sc, &sched, Some(&TieGroups::of(&sched)), &mut moved);
    // The hand-over 1 → 2 undone (its item cancelled): robots 1 and 2 change, and robot 0's
    // group falls to 2 with its plan as it was.
    let mut untied = sched.clone();
    for x in [1, 2] {
        let plan = &mut untied.plans[x];
        plan.actions
            .retain(|a| a.partner.is_none_or(|y| y + x != 3));
        plan.version += 1;
    }
    assert_eq!(TieGroups::of(&untied).tie(0), (0, 2));
    book.begin_round(&sc, &untied, Some(&TieGroups::of(&untied)), &mut moved);
    assert_eq!(
        moved.changed.list(),
        [0, 1, 2],
        "robot 0 may now pass the tie bound with robots it failed it with"
    );
    assert!(
        !moved.relocated.has(0) && !moved.grown.has(0),
        "nothing moved"
    );
    // Without the bound, only the plans that changed.
    let mut untied_only = BidBook::default();
    untied_only.begin_round(&sc, &sched, None, &mut moved);
    untied_only.begin_round(&sc, &untied, None, &mut moved);
    assert_eq!(moved.changed.list(), [1, 2]);
}

/// A set of `robots` moved, for both kinds of part.
fn moved_of(robots: &[RobotIdx]) -> Moved {
    let mut moved = Moved::default();
    moved.clear(300);
    for &x in robots {
        for k in PartKind::BOTH {
            moved.mark(k, x);
        }
    }
    moved
}

#[test]
fn kept_parts_hold_while_their_robots_did_not_move() {
    // The head part read robots 0 and 1, the tail part robot 1 alone.
    let mut j = job(1, [&[0, 1], &[1]]);
    assert_eq!(j.keep_holding(&moved_of(&[2])), 2);
    assert_eq!(j.keep_holding(&moved_of(&[0])), 1);
    assert!(j.parts[PartKind::Head].is_none() && j.parts[PartKind::Tail].is_some());
}

#[test]
fn a_part_falls_when_any_robot_it_read_moved() {
    // The head part read five robots: it holds while others move, and falls when only the
    // last it read moved; the tail part, which did not read robot 4, holds.
    let mut wide = job(1, [&[0, 1, 2, 3, 4], &[0, 1, 2, 3]]);
    assert_eq!(wide.keep_holding(&moved_of(&[5, 261])), 2);
    assert_eq!(wide.keep_holding(&moved_of(&[4])), 1);
    assert!(wide.parts[PartKind::Head].is_none() && wide.parts[PartKind::Tail].is_some());
    // A part with no robots holds whatever moved.
    let mut none = job(2, [&[], &[]]);
    assert_eq!(none.keep_holding(&moved_of(&[0, 1, 2, 133])), 2);
}

#[test]
fn old_jobs_are_found_where_they_were_or_by_key() {
    let sc = scenario();
    let sched = empty(&sc);
    let mut book = BidBook::default();
    for (k, s) in [(10, 1), (20, 2), (30, 3)] {
        let jobs = vec![job(s, [&[], &[]])];
        book.blocks.push(JobBlock {
            key: k,
            ends: [Some(s as NodeId), None],
            holder: 0,
            span: 1,
            jobs,
        });
    }
    book.begin_round(&sc, &sched, None, &mut Moved::default());
    let mut take = |i, k| book.take_old_block(i, k).map(|b| (b.jobs[0].s, b.ends[0]));
    assert_eq!(take(0, 10), Some((1, Some(1))), "in place");
    assert_eq!(take(0, 30), Some((3, Some(3))), "moved up");
    assert!(take(1, 40).is_none(), "new item");
    assert!(book.take_old_block(2, 30).is_none(), "taken once");
    book.end_blocks();
    assert!(book.old_blocks.is_empty());
}

/// Blocks of jobs for the joining robots listed (the holders' spans 1, 2, 3, …).
fn blocks(lists: &[&[RobotIdx]]) -> Vec<JobBlock> {
    lists
        .iter()
        .enumerate()
        .map(|(i, robots)| JobBlock {
            key: i as u64 + 1,
            ends: [None, None],
            holder: 0,
            span: i + 1,
            jobs: robots.iter().map(|&s| job(s, [&[], &[]])).collect(),
        })
        .collect()
}

fn joining(book: &BidBook) -> Vec<Vec<RobotIdx>> {
    book.blocks
        .iter()
        .map(|b| b.jobs.iter().map(|j| j.s).collect())
        .collect()
}

#[test]
fn the_budget_keeps_the_first_jobs_by_joining_robot() {
    let sc = scenario();
    let sched = empty(&sc);
    let mut book = BidBook {
        blocks: blocks(&[&[3, 1, 2], &[2, 0, 3], &[1]]),
        ..BidBook::default()
    };
    book.cut_to_budget(&sched, 5, u64::MAX);
    assert_eq!(joining(&book), [vec![3, 1, 2], vec![0, 2], vec![]]);
}

#[test]
fn the_work_budget_keeps_the_first_jobs_whose_work_it_holds() {
    // Plans of different lengths, so the jobs' work differs.
    let sc = scenario();
    let (_, sched) = planned(&sc);
    let lens: Vec<usize> = sched.plans.iter().map(|p| p.actions.len()).collect();
    assert!(
        lens.iter().any(|&l| l != lens[0]),
        "plans of one length: {lens:?}"
    );
    let lists: [&[RobotIdx]; 3] = [&[3, 1, 2], &[2, 0, 3], &[1, 0]];
    // In block order, by joining robot within a block: each job's work.
    let order: Vec<(usize, RobotIdx, u64)> = lists
        .iter()
        .enumerate()
        .flat_map(|(i, l)| {
            let mut l = l.to_vec();
            l.sort_unstable();
            l.into_iter().map(move |s| (i, s))
        })
        .map(|(i, s)| (i, s, job_work(i + 1, lens[s])))
        .collect();
    for k in 0..=order.len() {
        // Exactly the work of the first k jobs, then one short of the next job's.
        let first: u64 = order[..k].iter().map(|o| o.2).sum();
        let next = order.get(k).map_or(0, |o| o.2 - 1);
        for budget in [first, first + next] {
            let mut book = BidBook {
                blocks: blocks(&lists),
                ..BidBook::default()
            };
            let kept = book.cut_to_budget(&sched, usize::MAX, budget);
            assert_eq!(kept, first, "budget {budget}");
            let mut want = vec![Vec::new(); lists.len()];
            for &(i, s, _) in &order[..k] {
                want[i].push(s);
            }
            let got: Vec<Vec<RobotIdx>> = joining(&book)
                .into_iter()
                .map(|mut g| {
                    g.sort_unstable();
                    g
                })
                .collect();
            assert_eq!(got, want, "budget {budget}");
        }
    }
}

#[test]
fn a_job_costs_its_span_times_the_square_of_the_joining_plan() {
    assert_eq!(job_work(0, 0), 1, "no bid is free");
    assert_eq!(job_work(0, 3), 9, "an empty span counts as one leg");
    assert_eq!(job_work(2, 10), 200);
}

#[test]
fn runs_leave_the_book_consistent_and_a_kept_round_stands() {
    let sc = scenario();
    let (mut auction, mut sched) = planned(&sc);
    assert_invariant(&auction.book, &sched);
    assert!(!auction.book.seen.is_empty(), "the final round is kept");
    assert!(!auction.book.blocks.is_empty());
    // Nothing changed since: the next run's first round is the kept one, every part a hit.
    let (before, cost) = (auction.stats, sched.cost());
    auction.run(&sc, &mut sched, &mut Vec::new());
    assert_invariant(&auction.book, &sched);
    assert_eq!(auction.stats.cache_misses, before.cache_misses);
    assert!(auction.stats.cache_hits > before.cache_hits);
    assert_eq!(sched.cost(), cost);
    // Forgetting the cache forgets the kept round.
    auction.clear_cache();
    assert!(auction.book.seen.is_empty() && auction.book.blocks.is_empty());
}

#[test]
fn list_custody_and_prune_follow_the_items_in_custody() {
    let sc = scenario();
    let (auction, sched) = planned(&sc);
    let mut book = auction.book.clone();
    book.list_custody(&sched);
    let mut items: Vec<ItemIdx> = book.custody.iter().map(|c| c.item).collect();
    items.sort_unstable();
    items.dedup();
    assert_eq!(items, (0..sc.items.len()).collect::<Vec<_>>());
    // With nothing in custody every holder side goes.
    book.custody.clear();
    book.prune();
    assert!(book.holders.is_empty());
    // Insertion bids of placed items go too.
    book.prune_insertions(&[], sched.plans.len());
    assert!(book.insertions.is_empty());
}
