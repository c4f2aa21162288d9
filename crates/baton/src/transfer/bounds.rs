//! The lower bounds of the transfer search: one pure function per bound, and the switches
//! ([`Bound`], [`BoundSet`]) that turn each off for the property test.
//!
//! Start at `docs/transfer-bounds.md`: a table of every bound here with its formula, why it is
//! sound and the test that guards it. Each function's doc comment names its row there. A bound
//! is *sound* when it never exceeds the cost change of any candidate it is applied to; the
//! search skips a candidate (or a whole class of them) only when such a bound already reaches
//! the best cost found so far.
//!
//! Switching a bound off replaces it by its weakest value (no prune, a gain of ∞, a
//! penalty of 0, a time as early as −∞), so every subset of switches is still a set of sound
//! bounds: the best transfer must not depend on which are on. The property test
//! `transfer_bounds::no_single_bound_changes_the_best_transfer` turns them off one at a time.

use crate::tol;

/// One lower bound of the transfer search (the row of the same name in
/// `docs/transfer-bounds.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bound {
    /// A variant and class of candidates is skipped when even its cheapest conceivable
    /// candidate cannot lower the cost (`bounds::whole_bid`).
    WholeBid,
    /// A candidate that cannot meet m's hard deadline is skipped (`bounds::m_gain`).
    MDeadline,
    /// A candidate (or a hand-over with all its release/pickup positions) is skipped when
    /// its lower bound reaches the best so far (`bounds::candidate`).
    Candidate,
    /// The lateness r's later actions can lose is at most all of theirs, walked downstream
    /// with what r saves (`HolderBounds::downstream_walk`).
    DownstreamWalk,
    /// ... and at most the exact gain of the schedule with only r's action dropped
    /// (`HolderBounds::drop_gain`, `bounds::shade_up`), which also floors m's delivery.
    DropGain,
    /// m loses at most its lateness now less its lateness at the earliest delivery
    /// (`bounds::m_gain`).
    MGain,
    /// No action gets earlier in a candidate than now by more than the holder's
    /// `max_advance`, so s's stored times less that bound its arrivals.
    MaxAdvance,
    /// s's detours and waits push back s's late deliveries one for one (`bounds::s_delay`,
    /// `bounds::s_delays_handover_then_release`, `bounds::s_delays_pickup_then_send`).
    SDelay,
    /// A known delay of one of s's actions pushes back its run of late deliveries through
    /// ties (`bounds::tied_push`).
    TiedPush,
    /// With a relay, the third robot's half is no earlier than s brings m, which pushes back
    /// its late deliveries (`bounds::relay_push`).
    RelayPush,
    /// r's later actions gain at most the time r saves, times how many of them are late
    /// (`bounds::saved_time_gain`).
    RSavedTime,
    /// r's action after the change is no earlier than the hand-over allows, which pushes back
    /// r's late deliveries (`bounds::r_push`).
    RPush,
    /// When r delivered m itself, m's own lateness can grow (`bounds::m_growth`).
    MLater,
    /// A candidate is priced from below over the floors' schedule before any region walk
    /// (`Evaluator::exceeds_from_floors`).
    Floors,
    /// The region walk stops as soon as the candidate's cost reaches the best so far
    /// (`Evaluator::delta_below`'s cutoff).
    Cutoff,
    /// A joint bid's pickup position from which m cannot reach its dropoff by its hard
    /// deadline is skipped whole (`bounds::joint_misses_deadline`).
    JointDeadline,
}

impl Bound {
    /// Every bound, in the order of `docs/transfer-bounds.md`.
    pub const ALL: [Bound; 16] = [
        Bound::WholeBid,
        Bound::MDeadline,
        Bound::Candidate,
        Bound::DownstreamWalk,
        Bound::DropGain,
        Bound::MGain,
        Bound::MaxAdvance,
        Bound::SDelay,
        Bound::TiedPush,
        Bound::RelayPush,
        Bound::RSavedTime,
        Bound::RPush,
        Bound::MLater,
        Bound::Floors,
        Bound::Cutoff,
        Bound::JointDeadline,
    ];

    #[inline]
    fn bit(self) -> u32 {
        1 << self as u32
    }
}

/// Which of the search's bounds are on (all by default).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoundSet(u32);

impl BoundSet {
    /// Every bound on: the planner's search.
    pub const ALL: BoundSet = BoundSet((1 << Bound::ALL.len()) - 1);
    /// Every bound off: every candidate is priced in full (the exhaustive oracle).
    pub const NONE: BoundSet = BoundSet(0);

    /// This set with every bound off but **Cutoff**: what a search with a zone-bound robot
    /// uses. The bounds read the map's distances, and a zone's are longer; a bound built on
    /// one distance (`d(pickup, dropoff) / speed`) stays below, but one built on a difference
    /// of distances (a detour, what a robot saves) need not, so every candidate is priced in
    /// full by the evaluator, which times each robot in its own zone. The cutoff compares
    /// exact prices, so it stays.
    pub fn exact_only(self) -> BoundSet {
        BoundSet(self.0 & Bound::Cutoff.bit())
    }

    /// This set with `b` off.
    pub fn without(self, b: Bound) -> BoundSet {
        BoundSet(self.0 & !b.bit())
    }

    /// Whether `b` is on.
    #[inline]
    pub fn has(self, b: Bound) -> bool {
        self.0 & b.bit() != 0
    }

    /// `value` when `b` is on, else `off` (the bound's weakest value).
    #[inline]
    pub(super) fn pick(self, b: Bound, value: impl FnOnce() -> f64, off: f64) -> f64 {
        if self.has(b) {
            value()
        } else {
            off
        }
    }
}

impl Default for BoundSet {
    fn default() -> Self {
        BoundSet::ALL
    }
}

/// **WholeBid** (docs/transfer-bounds.md): the least cost change of any candidate of one
/// variant and class. r saves at most `saved_dist` (its detour to the action s takes over: a
/// hand-over point on its route or off it costs no less), s must at least visit that action's
/// place (`visit`, its cheapest insertion there, with the lateness that detour adds), every
/// transfer pays `fixed`, and at most `gain` (downstream) plus `gain_m` (m itself) of lateness
/// can go.
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::WholeBid`).
#[inline]
pub(super) fn whole_bid(
    fixed: f64,
    dc: f64,
    saved_dist: f64,
    visit: f64,
    gain: f64,
    gain_m: f64,
) -> f64 {
    fixed - dc * saved_dist + visit - gain - gain_m
}

/// **MGain** and **MDeadline** (docs/transfer-bounds.md): the most priced lateness m itself
/// can lose when its new delivery is no earlier than `t_del` (`m_now`: its priced lateness
/// now, when r delivers it itself; otherwise m's delivery is downstream and counted there, so
/// 0). `None` when `t_del` misses m's hard deadline: no such candidate is feasible.
/// Sound: m's lateness is non-decreasing in its delivery time.
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::MGain`, `Bound::MDeadline`).
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn m_gain(
    on: BoundSet,
    r_delivers: bool,
    hard: bool,
    latest: f64,
    k_late: f64,
    m_now: f64,
    t_del: f64,
) -> Option<f64> {
    if !r_delivers {
        return Some(0.0);
    }
    if on.has(Bound::MDeadline) && hard && tol::past(t_del, latest) {
        return None;
    }
    let new = on.pick(Bound::MGain, || (t_del - latest).max(0.0) * k_late, 0.0);
    Some((m_now - new).max(0.0))
}

/// **JointDeadline** (docs/transfer-bounds.md): whether every joint bid in which r picks a
/// hard item m up right after its action `i` misses m's deadline `latest`. r starts action `i` no
/// earlier than its stored time `t_i` (a joint bid only adds actions and ties to the schedule,
/// and neither makes a time earlier), so it is at the pickup no earlier than
/// `t_i + dur_i + d(loc_i, pickup) / v_r` (`at_pickup`); m then takes at least the pickup's
/// duration and the drive from pickup to dropoff at the faster robot's speed (`carry`: a
/// hand-over point off the straight way only adds to it, by the triangle inequality). A hard
/// deadline missed is infeasible, so no candidate of that position can be bid.
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::JointDeadline`; the joint bids of hard items left out of a plan of the others).
#[inline]
pub(super) fn joint_misses_deadline(at_pickup: f64, carry: f64, latest: f64) -> bool {
    tol::past(at_pickup + carry, latest)
}

/// **Hopeless** (docs/transfer-bounds.md): the least cost change of any transfer of the item,
/// whoever joins, in one variant: r saves at most `saved_dist` of distance, at most `gain`
/// (downstream) and `m_now` (m's own lateness) can go, and every transfer pays `tc`. When
/// this is no gain for both variants, the auction asks no robot for a bid
/// ([`super::Holder::hopeless`]). Sound as **WholeBid**, of which it is the part that does not
/// depend on s (s's visit and fixed cost left out, both ≥ 0).
///
/// Guard: `properties::transfer_bounds_skip_nothing_better` (a hopeless holder has no bid
/// with every candidate priced). Not switched: the search never reads it.
#[inline]
pub(super) fn hopeless(tc: f64, dc: f64, saved_dist: f64, gain: f64, m_now: f64) -> f64 {
    tc - dc * saved_dist - gain - m_now
}

/// **MaxAdvance** (docs/transfer-bounds.md): the most any action of any robot can get earlier
/// in a candidate than now: what dropping r's action saves r (`saved`: its detour, duration
/// and wait), plus, when that action was a hand-over with a third robot, what that robot waits
/// there now (`partner_wait`). A candidate only adds actions and ties (which only delay)
/// besides that drop; times are max-plus in their predecessors, and a path holds each of the
/// two at most once.
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::MaxAdvance`) and the regression `properties::bounds_hold_when_a_relay_partner_goes_sooner`.
#[inline]
pub(super) fn max_advance(saved: f64, partner_wait: Option<f64>) -> f64 {
    partner_wait.map_or(saved, |w| saved + w)
}

/// **Candidate** (docs/transfer-bounds.md): a candidate's cost change is at least its distance
/// change priced (`dist_cost`), plus the transfer and fixed costs, less the most lateness it can
/// remove, plus the lateness it must add (`penalties`, summed in order). Sound when each term
/// is: each is one of the rows below.
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::Candidate`) and `properties::transfer_bounds_skip_nothing_better` (all on against every
/// candidate priced).
#[inline]
pub(super) fn candidate<const N: usize>(
    dist_cost: f64,
    fixed: f64,
    removable: f64,
    penalties: [f64; N],
) -> f64 {
    penalties
        .iter()
        .fold(dist_cost + fixed - removable, |acc, &p| acc + p)
}

/// **DropGain** (docs/transfer-bounds.md): the exact gain of the schedule with only r's
/// release (acquisition) dropped, shaded up a little for rounding. A candidate only adds
/// actions and ties to that schedule, so none of its times is earlier than there.
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::DropGain`).
#[inline]
pub(super) fn shade_up(gain: f64) -> f64 {
    gain * (1.0 + tol::REL) + tol::REL
}

/// **SDelay** (docs/transfer-bounds.md): one insertion into s's plan that makes s wait `wait`
/// and drive `detour` further delays every action after it by at least that (while s's stored
/// times hold, before its first tie), and so pushes back its `run` late deliveries one for one
/// (`Plan::late_run`). `kt` prices a unit of time, `kv` a unit of distance.
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::SDelay`).
#[inline]
pub(super) fn s_delay(kt: f64, wait: f64, kv: f64, detour: f64, run: f64) -> f64 {
    (kt * wait + kv * detour) * run
}

/// **SDelay**, "s delivers" with the release after the hand-over: the hand-over delays s's
/// actions from it by `at_handover` (priced per late delivery), the release those after it by
/// `at_release` more. Those after the release are late by at least the release's delay; the
/// runs between the two by the hand-over's (`run_handover` − `run_release` of them at least).
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::SDelay`).
#[inline]
pub(super) fn s_delays_handover_then_release(
    at_handover: f64,
    run_handover: f64,
    at_release: f64,
    run_release: f64,
) -> f64 {
    (at_release * run_release)
        .max(at_handover * (run_handover - run_release).max(0.0) + at_release * run_release)
}

/// **SDelay**, "s retrieves" with the pickup before the send: the pickup delays s's actions
/// after it by `at_pickup`, the send those after it by `at_send` more (as
/// [`s_delays_handover_then_release`], the earlier delay alone being the other bound).
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::SDelay`).
#[inline]
pub(super) fn s_delays_pickup_then_send(
    at_pickup: f64,
    run_pickup: f64,
    at_send: f64,
    run_send: f64,
) -> f64 {
    (at_pickup * run_pickup).max(at_pickup * (run_pickup - run_send).max(0.0) + at_send * run_send)
}

/// **TiedPush** (docs/transfer-bounds.md): an action of s later than stored by `delay` pushes
/// back, one for one at `per_unit`, each late delivery on its run through ties (`run`, asked
/// only when the delay is positive: see `TiedRuns`). The edges a run follows are all still
/// there in a candidate, so every action on it is later by the same amount.
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::TiedPush`).
#[inline]
pub(super) fn tied_push(per_unit: f64, delay: f64, run: impl FnOnce() -> f64) -> f64 {
    if delay > 0.0 {
        per_unit * delay * run()
    } else {
        0.0
    }
}

/// **RelayPush** (docs/transfer-bounds.md): r's release was a hand-over to a third robot t,
/// whose half (stored at `t_tie`) now waits for s to bring m at `t_rel` at the earliest: it
/// pushes back t's `run_t` late deliveries by the difference. Also returns how much earlier
/// than now t's half can be at most (the relay's gain, used by [`saved_time_gain`]).
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::RelayPush`).
#[inline]
pub(super) fn relay_push(kt: f64, t_rel: f64, t_tie: f64, run_t: f64) -> (f64, f64) {
    (
        kt * (t_rel - t_tie).max(0.0) * run_t,
        (t_tie - t_rel).max(0.0),
    )
}

/// **RSavedTime** (docs/transfer-bounds.md): r's actions after the change (and what they reach
/// through ties) can get earlier by at most `gain` (the time r saves), so their lateness falls
/// by at most `k_late` per unit for each of the `late` of them that are late, and never by more
/// than the walked bound `walked`.
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::RSavedTime`).
#[inline]
pub(super) fn saved_time_gain(walked: f64, k_late: f64, late: u32, gain: f64) -> f64 {
    walked.min(k_late * f64::from(late) * gain)
}

/// **RPush** (docs/transfer-bounds.md): r's next action after the change can be no earlier
/// than `next`, so a delay past its stored time `stored` pushes back r's `run` late deliveries
/// from there one for one.
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::RPush`).
#[inline]
pub(super) fn r_push(kt: f64, next: f64, stored: f64, run: f64) -> f64 {
    kt * (next - stored).max(0.0) * run
}

/// **MLater** (docs/transfer-bounds.md): when r delivered m itself, m's priced lateness in the
/// candidate is at least `lb`, while the removable bound let it fall to `credited`: the
/// difference is lateness the other terms leave out (shaded down for rounding).
///
/// Guard: `tests/transfer_bounds.rs::no_single_bound_changes_the_best_transfer` (switch
/// `Bound::MLater`).
#[inline]
pub(super) fn m_growth(lb: f64, credited: f64) -> f64 {
    tol::shade_down(lb - credited).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_turns_each_bound_off_alone() {
        for b in Bound::ALL {
            let set = BoundSet::ALL.without(b);
            assert!(!set.has(b));
            assert!(Bound::ALL.iter().filter(|&&o| o != b).all(|&o| set.has(o)));
            assert!(!BoundSet::NONE.has(b));
        }
        assert_eq!(BoundSet::default(), BoundSet::ALL);
    }

    #[test]
    fn the_candidate_bound_sums_in_order() {
        let (a, b, c) = (0.1, 0.2, 0.3);
        assert_eq!(candidate(a, b, c, [1.0, 2.0]), a + b - c + 1.0 + 2.0);
        assert_eq!(candidate(a, b, c, []), a + b - c);
    }

    #[test]
    fn m_gain_is_what_m_can_lose() {
        let all = BoundSet::ALL;
        // r hands m on: its delivery is counted downstream.
        assert_eq!(m_gain(all, false, true, 10.0, 1.0, 5.0, 99.0), Some(0.0));
        // Delivered at 12 with due 10: lateness 2 at the least, of 5 now.
        assert_eq!(m_gain(all, true, false, 10.0, 1.0, 5.0, 12.0), Some(3.0));
        assert_eq!(m_gain(all, true, true, 10.0, 1.0, 0.0, 12.0), None);
        let off = all.without(Bound::MGain).without(Bound::MDeadline);
        assert_eq!(m_gain(off, true, true, 10.0, 1.0, 5.0, 12.0), Some(5.0));
    }
}
