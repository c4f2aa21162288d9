//! What a cached bid remembers: the plans it read with their versions ([`Deps`]), the keys the
//! caches use, and the two parts of a transfer bid ([`PartKind`], [`PartBid`], [`TransferJob`]).
//!
//! Start with [`Deps`] and [`deps_hold`]: a bid holds while every plan it read keeps the version
//! it read. The rest is how the transfer bids of one round are laid out so that checking that
//! costs a bit test ([`TransferJob::keep_holding`]).

use crate::model::{ItemIdx, RobotIdx};
use crate::moves::Move;
use crate::schedule::Schedule;
use smallvec::SmallVec;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::ops::{Index, IndexMut};
use std::sync::Arc;

/// A fast hasher for the packed integer keys of the bid caches.
#[derive(Default)]
pub(super) struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ b as u64).wrapping_mul(0x517c_c1b7_2722_0a95);
        }
    }
    fn write_u64(&mut self, x: u64) {
        // splitmix64's finalizer: every input bit reaches the low bits (bucket) and the high bits
        // (tag) that the table uses.
        let mut z = (self.0 ^ x).wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        self.0 = z ^ (z >> 31);
    }
}

/// A hash map on [`key`]s.
pub(super) type FastMap<K, V> = HashMap<K, V, BuildHasherDefault<KeyHasher>>;

/// A cache key of an item and a robot: the item in bits 40 and up.
#[inline]
pub(super) fn key(m: ItemIdx, r: RobotIdx) -> u64 {
    ((m as u64) << 40) ^ r as u64
}

/// The item of a [`key`].
#[inline]
pub(super) fn key_item(k: u64) -> ItemIdx {
    (k >> 40) as ItemIdx
}

/// One plan a bid read, with the version it read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct PlanRead {
    /// The robot whose plan it is.
    pub robot: RobotIdx,
    /// Its version when read.
    pub version: u64,
}

/// The plans a bid was computed from, with their versions: the bid holds while they do. Bids
/// read two or three plans, so they are kept inline.
pub(super) type Deps = SmallVec<[PlanRead; 4]>;

/// The two parts of a transfer bid (see [`crate::transfer::Part`]): candidates that read the
/// joining or holding robot's Start, and those that do not. The tail part is checked against
/// each plan's `tail_version`, which a Start moving on schedule leaves alone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum PartKind {
    /// Candidates that read a Start: checked against plan versions.
    Head,
    /// Candidates that do not: checked against tail versions.
    Tail,
}

impl PartKind {
    /// Both kinds, in the order of [`crate::transfer::best_transfer_parts`]' arrays.
    pub const BOTH: [PartKind; 2] = [PartKind::Head, PartKind::Tail];
}

/// One value per [`PartKind`], laid out as the `[head, tail]` arrays of
/// [`crate::transfer::best_transfer_parts`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct ByPart<T>(pub [T; 2]);

impl<T> Index<PartKind> for ByPart<T> {
    type Output = T;
    #[inline]
    fn index(&self, k: PartKind) -> &T {
        &self.0[k as usize]
    }
}

impl<T> IndexMut<PartKind> for ByPart<T> {
    #[inline]
    fn index_mut(&mut self, k: PartKind) -> &mut T {
        &mut self.0[k as usize]
    }
}

/// Whether every plan a bid read still has the version it read.
pub(super) fn deps_hold(sched: &Schedule, deps: &Deps) -> bool {
    deps.iter()
        .all(|d| d.version == sched.plans[d.robot].version)
}

/// A set of robots as one bit per robot.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(super) struct RobotBits(Vec<u64>);

impl RobotBits {
    /// Empty, for a fleet of `robots` (the allocation kept).
    fn clear(&mut self, robots: usize) {
        self.0.clear();
        self.0.resize(robots.div_ceil(64), 0);
    }

    /// Adds robot `x`.
    #[inline]
    fn set(&mut self, x: RobotIdx) {
        self.0[x / 64] |= 1 << (x % 64);
    }

    /// Whether robot `x` is in.
    #[inline]
    pub fn has(&self, x: RobotIdx) -> bool {
        self.0.get(x / 64).is_some_and(|w| w & (1 << (x % 64)) != 0)
    }
}

/// A set of robots listed in robot order, with one bit per robot for lookups.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(super) struct RobotList {
    list: Vec<RobotIdx>,
    bits: RobotBits,
}

impl RobotList {
    /// Empty, for a fleet of `robots` (the allocations kept).
    fn clear(&mut self, robots: usize) {
        self.list.clear();
        self.bits.clear(robots);
    }

    /// Adds robot `x`, above every robot already in.
    pub fn push(&mut self, x: RobotIdx) {
        debug_assert!(self.list.last().is_none_or(|&y| y < x));
        self.list.push(x);
        self.bits.set(x);
    }

    /// The robots, in robot order.
    pub fn list(&self) -> &[RobotIdx] {
        &self.list
    }

    /// Whether robot `x` is in.
    #[inline]
    pub fn has(&self, x: RobotIdx) -> bool {
        self.bits.has(x)
    }
}

/// The robots whose plan (for head parts) or plan tail (for tail parts) moved since the kept
/// blocks were made: one bit per robot. Of the moved robots, those whose plan may now pass a
/// pair filter it failed then are also listed as *grown* (see
/// [`super::filters::reach_shrank`]: a robot moving on schedule on a grid is not), and those
/// whose places moved at all (another route, or the Start elsewhere) are marked *relocated*:
/// the filters' answers for the others are those of last round. The moved robots and those
/// back in service (whose versions need not move) are listed as *changed*.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(super) struct Moved {
    bits: ByPart<RobotBits>,
    /// The robots whose plan moved or that came back into service.
    pub changed: RobotList,
    /// The changed robots whose places moved.
    pub relocated: RobotList,
    /// The changed robots that may pass a filter they failed.
    pub grown: RobotList,
}

impl Moved {
    /// Nothing moved, for a fleet of `robots` (the allocations kept).
    pub fn clear(&mut self, robots: usize) {
        for bits in &mut self.bits.0 {
            bits.clear(robots);
        }
        for set in [&mut self.changed, &mut self.relocated, &mut self.grown] {
            set.clear(robots);
        }
    }

    /// Every robot of a fleet of `robots` moved, changed, was relocated and grew.
    pub fn all(&mut self, robots: usize) {
        self.clear(robots);
        for x in 0..robots {
            for k in PartKind::BOTH {
                self.mark(k, x);
            }
            for set in [&mut self.changed, &mut self.relocated, &mut self.grown] {
                set.push(x);
            }
        }
    }

    /// Marks robot `x` as moved for parts of kind `k`.
    pub fn mark(&mut self, k: PartKind, x: RobotIdx) {
        self.bits[k].set(x);
    }

    /// Whether robot `x` moved for parts of kind `k`.
    #[inline]
    pub fn has(&self, k: PartKind, x: RobotIdx) -> bool {
        self.bits[k].has(x)
    }
}

/// A set of robots cleared in O(1): one stamp per robot, and the stamp of the current set
/// (the joining robots a block had jobs for; the robots a plan-index query has returned).
#[derive(Clone, Debug, Default)]
pub(super) struct RobotMarks {
    /// Per robot, the set it was last marked in.
    stamp: Vec<u32>,
    /// The current set.
    now: u32,
}

impl RobotMarks {
    /// Starts an empty set over a fleet of `robots`.
    pub fn begin(&mut self, robots: usize) {
        self.stamp.resize(robots, 0);
        self.now = self.now.wrapping_add(1);
        if self.now == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.now = 1;
        }
    }

    /// Puts robot `s` in the set.
    #[inline]
    pub fn mark(&mut self, s: RobotIdx) {
        self.stamp[s] = self.now;
    }

    /// Whether robot `s` is in the set.
    #[inline]
    pub fn marked(&self, s: RobotIdx) -> bool {
        self.stamp[s] == self.now
    }
}

/// The robots whose plans a part of a transfer bid read. Bids read two or three plans, so they
/// are kept inline.
pub(super) type Reads = SmallVec<[RobotIdx; 4]>;

/// One part of a transfer bid: the best move of that part (shared with the round's bids,
/// since most are looked at and not applied), and the robots whose plans it read. No version
/// is kept: a kept part holds while none of those robots is in [`Moved`] for its kind (the
/// book compares each plan's versions with last round's once per round, not once per part).
#[derive(Clone, Debug)]
pub(super) struct PartBid {
    /// The part's best move, if any lowers the cost.
    pub bid: Option<Arc<Move>>,
    /// The robots whose plans it read.
    pub reads: Reads,
}

/// A transfer bid's parts, held in its job: checking a kept part reads nothing behind a
/// pointer (in a request's first round every moving robot has moved, and a pointer per pair
/// is a cache miss per pair).
pub(super) type Parts = ByPart<Option<PartBid>>;

/// One transfer bid to place: the block's item, held by `r`, joining robot `s`, and its parts
/// once known.
#[derive(Clone, Debug)]
pub(super) struct TransferJob {
    /// The robot holding it.
    pub r: RobotIdx,
    /// The joining robot, who owns the bid.
    pub s: RobotIdx,
    /// Both parts; `None` for a part still to compute.
    pub parts: Parts,
}

impl TransferJob {
    /// The job of the pair (`r`, `s`), with no part known.
    pub fn new(r: RobotIdx, s: RobotIdx) -> Self {
        TransferJob {
            r,
            s,
            parts: ByPart([None, None]),
        }
    }

    /// The better of the two parts' moves (tail on a tie), if either has one.
    pub fn best(&self) -> Option<&Arc<Move>> {
        let ByPart([head, tail]) = &self.parts;
        let hb = head.as_ref().and_then(|p| p.bid.as_ref());
        let tb = tail.as_ref().and_then(|p| p.bid.as_ref());
        match (hb, tb) {
            (Some(h), Some(t)) => Some(if h.delta < t.delta { h } else { t }),
            (h, t) => h.or(t),
        }
    }

    /// Puts the computed parts of `out` (`None`: not computed) into the job.
    pub fn fill(&mut self, out: ByPart<Option<PartBid>>) {
        for (slot, part) in self.parts.0.iter_mut().zip(out.0) {
            if part.is_some() {
                *slot = part;
            }
        }
    }

    /// How many parts are still to compute.
    pub fn missing(&self) -> usize {
        self.parts.0.iter().filter(|p| p.is_none()).count()
    }

    /// The plans both parts read, with their versions now (a bid's conflicts are checked on
    /// the robots changed in this round, so the robots are what matters here).
    pub fn deps(&self, sched: &Schedule) -> Deps {
        self.parts
            .0
            .iter()
            .flatten()
            .flat_map(|p| p.reads.iter())
            .map(|&robot| PlanRead {
                robot,
                version: sched.plans[robot].version,
            })
            .collect()
    }

    /// Drops the parts of a job kept from the last round that read a plan which moved since
    /// (`moved`); returns how many parts it keeps (cache hits).
    pub fn keep_holding(&mut self, moved: &Moved) -> u64 {
        let mut hits = 0;
        for k in PartKind::BOTH {
            let part = &mut self.parts[k];
            let holds = part
                .as_ref()
                .is_some_and(|p| p.reads.iter().all(|&x| !moved.has(k, x)));
            if holds {
                hits += 1;
            } else {
                *part = None;
            }
        }
        hits
    }
}

/// A small deterministic generator for the auction's unit tests: numbers below `n`, from a
/// 64-bit linear congruential sequence started at `seed`.
#[cfg(test)]
pub(super) fn test_rng(mut seed: u64) -> impl FnMut(usize) -> usize {
    move |n| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 33) as usize % n
    }
}
