//! The holder side of a transfer bid: what every bid for item m held by robot r shares, whoever
//! the joining robot s ([`Holder`], made by [`holder_side`] once per item and holder), and the
//! bounds on what giving up r's release or acquisition of m can gain ([`HolderBounds`]).
//!
//! When r drops its release (or acquisition) of m, its later actions get earlier by at most the
//! time that action took (its detour, duration and wait), and so does everything downstream of
//! them through transfer ties (times are max-plus in their predecessors). When that action was
//! a hand-over with a third robot t, t's half can move earlier by at most what t waits there
//! now, plus that saving. s only gains actions, so nothing of s gets earlier on its own account;
//! r's actions before the change keep their stored times (a tie making them earlier would close
//! a cycle through the change). s's actions keep theirs only before s's first tie
//! (`Search::s_tie`).

use super::bounds::{self, shade_up, Bound, BoundSet};
use super::candidates::{PerVariant, Variant};
use crate::delta::{wait_at, Floors};
use crate::map::Metric;
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{custody, Evaluator};
use crate::schedule::{lateness, Action, ActionKind, Schedule};
use crate::tol;

/// Bounds on what a transfer of an item r holds can gain (see [`holder_side`]); `None` in a
/// [`Holder`] when they could not be made (a hand-over's other half not found).
#[derive(Clone, Copy, Debug)]
pub(super) struct HolderBounds {
    /// Priced lateness of m now, when r delivers it itself (`r_delivers`; 0 otherwise).
    pub m_lateness: f64,
    /// r delivers m itself: m's new delivery has the bounds of `bounds::m_gain`. Otherwise
    /// m's delivery lies downstream of r's hand-over and is in the downstream gains.
    pub r_delivers: bool,
    /// Per variant, the most priced lateness everything but a direct m can lose when r no
    /// longer makes its release (acquisition) of m, walked downstream with what r saves
    /// (**DownstreamWalk**; ∞ when r holds m from the start, for "s retrieves").
    pub downstream_walk: PerVariant<f64>,
    /// Per variant, the exact gain of the schedule with only that action dropped, shaded up
    /// (**DropGain**; ∞ when not known).
    pub drop_gain: PerVariant<f64>,
    /// How many of r's actions after its release (and what they reach through ties) are late.
    pub late_after_release: u32,
    /// When r's release is a hand-over to a third robot: how many actions downstream of that
    /// robot's half (and what they reach through ties) are late (0 otherwise).
    pub late_after_relay: u32,
    /// How many of r's actions after its acquisition (and what they reach through ties) are
    /// late, when the acquisition is a Retrieve (`None` otherwise).
    pub late_after_acquisition: Option<u32>,
    /// Per variant, the most any action of any robot can get earlier than now in a candidate
    /// (**MaxAdvance**): a candidate only adds actions and ties (which only delay) besides
    /// dropping r's release (acquisition), which lets r's next action get earlier by at most
    /// what that action took, and — when it was a hand-over with t — t's half by at most what t
    /// waits there now; everything else follows those by the edges it had, and a path holds
    /// both at most once each. ∞ for "s retrieves" when m is aboard at the start.
    pub max_advance: PerVariant<f64>,
    /// When r delivers m itself: the least priced lateness m's delivery can have in an "s
    /// retrieves" candidate (that of the schedule with only the acquisition dropped, shaded
    /// down; 0 when unknown; **DropGain**).
    pub m_floor_retrieving: f64,
}

impl HolderBounds {
    /// The most lateness everything but a direct m can lose in a candidate of variant `v`,
    /// with the bounds `on`: the tighter of the downstream walk and the drop gain.
    #[inline]
    pub(super) fn max_downstream_gain(&self, v: Variant, on: BoundSet) -> f64 {
        let walk = on.pick(
            Bound::DownstreamWalk,
            || self.downstream_walk[v],
            f64::INFINITY,
        );
        if on.has(Bound::DropGain) {
            walk.min(self.drop_gain[v])
        } else {
            walk
        }
    }

    /// m's floor in "s retrieves" with the bounds `on`.
    #[inline]
    pub(super) fn m_floor(&self, on: BoundSet) -> f64 {
        on.pick(Bound::DropGain, || self.m_floor_retrieving, 0.0)
    }
}

/// What every transfer bid for item `m` held by robot `r` shares, whoever the joining robot:
/// m's custody on r (acquisition `p`, release `q`), the bounds on what a transfer can gain, and
/// the robots those were read from. Computed once per item and holder by [`holder_side`].
#[derive(Clone, Debug)]
pub struct Holder {
    pub(super) m: ItemIdx,
    pub(super) r: RobotIdx,
    /// r's acquisition of m (position in its plan).
    pub(super) p: usize,
    /// r's release of m.
    pub(super) q: usize,
    pub(super) bounds: Option<HolderBounds>,
    /// Without `bounds`: the most lateness any candidate can remove (r's actions from its
    /// acquisition on and what they hold up through ties; ∞ when `bounds` do better).
    pub(super) max_removable: f64,
    /// Per variant, r's detour to its release (acquisition) of m: what r saves in distance
    /// when it no longer makes that action.
    pub(super) saved_dist: PerVariant<f64>,
    /// When m came to r from another robot: the earliest m can reach its dropoff at the top
    /// speed of the fleet as it was when this was made (the robot that handed m over may be
    /// faster than r and s); −∞ otherwise. Read by the whole-bid bound of every joining robot
    /// (with s's own speed, which may have joined since), so the fleet is scanned once per
    /// holder side, not once per bid.
    pub(super) relayed_earliest_delivery: f64,
    reads: Vec<RobotIdx>,
    /// Per variant, the times with only r's release (acquisition) of m dropped, and with a
    /// relay the other half of that hand-over tied to nothing: a candidate of that variant
    /// only inserts actions into that schedule and ties that half again, so it prices from
    /// below on these (**Floors**, [`Evaluator::exceeds_from_floors`]).
    pub(super) floors: PerVariant<Option<Floors>>,
}

impl Holder {
    /// The robots the holder side read (besides those noted before it was computed).
    pub fn reads(&self) -> &[RobotIdx] {
        &self.reads
    }

    /// Whether no transfer of this item can lower the cost, whoever joins: r saves at most the
    /// detour to its release or acquisition, the lateness that can go is bounded as in the
    /// whole-bid bounds, and every transfer pays the transfer cost (`bounds::hopeless`).
    pub fn hopeless(&self, sc: &Scenario, sched: &Schedule) -> bool {
        let Some(hb) = &self.bounds else {
            return false;
        };
        let rs = &sched.plans[self.r].actions;
        let dc = sc.params.distance_cost;
        let tc = sc.params.transfer_cost;
        let all = BoundSet::ALL;
        let gain = |v: Variant| {
            let most = hb.max_downstream_gain(v, all);
            bounds::hopeless(tc, dc, self.saved_dist[v], most, hb.m_lateness)
        };
        let a = gain(Variant::SDelivers);
        let b = if rs[self.p].carried {
            f64::INFINITY
        } else {
            gain(Variant::SRetrieves)
        };
        a.min(b) >= -tol::MIN_GAIN
    }
}

/// The shared part of every transfer bid for `m` held by `r` (`None` when r does not hold m).
/// The robots it reads are noted in `ev`; [`Holder`] keeps those not noted before the call, so
/// call it on fresh reads ([`Evaluator::begin_reads`]) to share it between bids.
pub fn holder_side(
    sc: &Scenario,
    sched: &Schedule,
    m: ItemIdx,
    r: RobotIdx,
    ev: &mut Evaluator,
) -> Option<Holder> {
    let rs = &sched.plans[r].actions;
    let (p, q) = custody(rs, m)?;
    let before = ev.reads.len();
    let mut floors = PerVariant([None, None]);
    let bounds = holder_bounds(sc, sched, r, p, q, ev, &mut floors);
    // Only r's actions from its acquisition on (and what they hold up through ties) can get
    // earlier; everything on s only gets later.
    let max_removable = match &bounds {
        Some(hb)
            if hb
                .max_downstream_gain(Variant::SRetrieves, BoundSet::ALL)
                .is_finite()
                || rs[p].carried =>
        {
            f64::INFINITY
        }
        _ => ev.downstream_late(sc, sched, r, p, f64::INFINITY, None).0,
    };
    let reads = ev.reads[before..].to_vec();
    Some(Holder {
        m,
        r,
        p,
        q,
        bounds,
        max_removable,
        saved_dist: PerVariant([detour(sc, rs, q), detour(sc, rs, p)]),
        relayed_earliest_delivery: relayed_earliest_delivery(sc, m, rs[p].kind),
        reads,
        floors,
    })
}

/// For an item r acquired by a hand-over (`acquisition` a TransferReceive): the earliest it
/// can reach its dropoff, at the fleet's top speed from its release; −∞ for any other
/// acquisition (see [`Holder::relayed_earliest_delivery`]).
fn relayed_earliest_delivery(sc: &Scenario, m: ItemIdx, acquisition: ActionKind) -> f64 {
    if acquisition != ActionKind::TransferReceive {
        return f64::NEG_INFINITY;
    }
    let it = &sc.items[m];
    let fastest = sc.robots.iter().map(|x| x.speed).fold(0.0, f64::max);
    it.earliest.0 + Metric::of(&*sc.map).dist(it.pickup, it.dropoff).0 / fastest
}

/// r's detour to its action `i`: what its plan saves in distance without it (on the map's
/// distances: it feeds bounds only, which a zoned robot's search switches off).
fn detour(sc: &Scenario, rs: &[Action], i: usize) -> f64 {
    let map = Metric::of(&*sc.map);
    (map.leg(rs[i - 1].loc, rs[i].loc) + map.leg(rs[i].loc, rs[i + 1].loc)
        - map.leg(rs[i - 1].loc, rs[i + 1].loc))
    .0
}

/// Where the other half of transfer action `a` is: robot and position.
pub(super) fn mate_of(sched: &Schedule, a: &Action) -> Option<(RobotIdx, usize)> {
    let t = a.partner?;
    Some((t, sched.plans[t].link_position(a.link)?))
}

/// What dropping r's release `q` of m allows: (downstream walk, late count after it, late
/// count after a relay's half, max advance).
fn release_side(
    sc: &Scenario,
    sched: &Schedule,
    r: RobotIdx,
    q: usize,
    save_q: f64,
    ev: &mut Evaluator,
) -> Option<(f64, u32, u32, f64)> {
    let rs = &sched.plans[r].actions;
    let (mut walk, n_a) = ev.downstream_late(sc, sched, r, q + 1, save_q, None);
    let mut n_t = 0;
    let mut partner_wait = None;
    if rs[q].kind == ActionKind::TransferSend {
        let (t, j) = mate_of(sched, &rs[q])?;
        let wait_t = wait_at(sc, sched, t, j);
        let (tied, late) = ev.downstream_late(sc, sched, t, j, wait_t + save_q, None);
        walk += tied;
        n_t = late;
        partner_wait = Some(wait_t);
    }
    Some((walk, n_a, n_t, bounds::max_advance(save_q, partner_wait)))
}

/// What dropping r's acquisition `p` of m allows: (max advance, downstream walk, late count
/// after it). `skip_q`: r's Deliver of m, left out (m's own bounds cover it).
#[allow(clippy::too_many_arguments)]
fn acquisition_side(
    sc: &Scenario,
    sched: &Schedule,
    r: RobotIdx,
    p: usize,
    save_p: f64,
    skip_q: Option<usize>,
    ev: &mut Evaluator,
) -> Option<(f64, f64, Option<u32>)> {
    let rs = &sched.plans[r].actions;
    if rs[p].carried {
        return Some((f64::INFINITY, f64::INFINITY, None));
    }
    Some(match rs[p].kind {
        ActionKind::Retrieve => {
            let (walk, n) = ev.downstream_late(sc, sched, r, p + 1, save_p, skip_q);
            (bounds::max_advance(save_p, None), walk, Some(n))
        }
        ActionKind::TransferReceive => {
            let (t, j) = mate_of(sched, &rs[p])?;
            let wait_t = wait_at(sc, sched, t, j);
            let own = ev.downstream_late(sc, sched, r, p + 1, save_p, skip_q).0;
            let tied = ev.downstream_late(sc, sched, t, j, wait_t + save_p, None).0;
            (bounds::max_advance(save_p, Some(wait_t)), own + tied, None)
        }
        _ => (f64::INFINITY, f64::INFINITY, None),
    })
}

/// The bounds of a transfer of m, held by r from `p` to `q` (see the module doc); the floors
/// of each variant are written to `floors`.
fn holder_bounds(
    sc: &Scenario,
    sched: &Schedule,
    r: RobotIdx,
    p: usize,
    q: usize,
    ev: &mut Evaluator,
    floors: &mut PerVariant<Option<Floors>>,
) -> Option<HolderBounds> {
    let pr = &sched.plans[r];
    let rs = &pr.actions;
    let v = sc.robots[r].speed;
    // Dropping an action saves its detour, its duration and any wait there (for its window).
    let save_q = detour(sc, rs, q) / v + rs[q].dur.0 + wait_at(sc, sched, r, q);
    let save_p = detour(sc, rs, p) / v + rs[p].dur.0 + wait_at(sc, sched, r, p);
    let r_delivers = rs[q].kind == ActionKind::Deliver;
    let skip_q = r_delivers.then_some(q);
    let (walk_a, n_a, n_t, advance_a) = release_side(sc, sched, r, q, save_q, ev)?;
    let (advance_b, walk_b, n_b) = acquisition_side(sc, sched, r, p, save_p, skip_q, ev)?;
    // The exact gains of the schedule with only that action dropped (see
    // `Evaluator::drop_gain`). With a relay, that hand-over's other half is tied to nothing
    // there: a candidate ties it again, which only delays. Those times are the floors too.
    let mut drop = PerVariant([f64::INFINITY; 2]);
    let mut f = Floors::default();
    if let Some((gain, _)) = ev.drop_gain(sc, sched, r, q, None, Some(&mut f)) {
        drop[Variant::SDelivers] = shade_up(gain);
        floors[Variant::SDelivers] = Some(f);
    }
    let mut m_floor_retrieving = 0.0;
    if !rs[p].carried
        && matches!(
            rs[p].kind,
            ActionKind::Retrieve | ActionKind::TransferReceive
        )
    {
        // The walk leaves out m's delivery only when r makes it (m's own bounds cover it);
        // when r hands m on, its delivery is downstream and counts.
        let mut f = Floors::default();
        if let Some((gain, m_after)) = ev.drop_gain(sc, sched, r, p, skip_q, Some(&mut f)) {
            drop[Variant::SRetrieves] = shade_up(gain);
            // r still delivers m in "s retrieves": no earlier than there.
            m_floor_retrieving = tol::shade_down(m_after);
            floors[Variant::SRetrieves] = Some(f);
        }
    }
    Some(HolderBounds {
        m_lateness: if r_delivers {
            lateness(sc, &rs[q], pr.times[q]).0 * sc.params.k_late
        } else {
            0.0
        },
        r_delivers,
        downstream_walk: PerVariant([walk_a, walk_b]),
        drop_gain: drop,
        late_after_release: n_a,
        late_after_relay: n_t,
        late_after_acquisition: n_b,
        max_advance: PerVariant([advance_a, advance_b]),
        m_floor_retrieving,
    })
}
