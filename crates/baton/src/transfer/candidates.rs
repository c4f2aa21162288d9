//! What a transfer candidate is: its variant ([`Variant`]), its class ([`Class`]), the
//! positions it changes and how its two new action sequences are built.
//!
//! A candidate of "s delivers" is (k, l, x, l2): r sends m to s at point x after r's action k,
//! s receives it after its action l and releases it after its action l2 ≥ l. A candidate of
//! "s retrieves" is (k, l, x, l2): s acquires m after its action l2 ≤ l, sends it at x after
//! its action l, and r receives it after its action k. The loops that produce them, hand-over
//! by hand-over and then release (pickup) position by position, are in `delivers.rs` and
//! `retrieves.rs`; each level checks its bounds before going deeper.

use crate::map::NodeId;
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::NEW_LINK;
use crate::points;
use crate::schedule::{Action, ActionKind};
use std::ops::{Index, IndexMut};

/// The two ways robot s can take part in m's transport by r.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Variant {
    /// r hands m to s, who takes over r's release of m (its Deliver or its hand-over on).
    SDelivers,
    /// s takes over r's acquisition of m (its Retrieve or hand-over in) and hands m to r.
    SRetrieves,
}

/// The two classes of candidates a transfer bid keeps a best for (see [`super::Part`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Class {
    /// Reads a robot's Start (every candidate, when the bid is not split).
    Head,
    /// Reads no Start: cached under the plans' tail versions.
    Tail,
}

impl Class {
    /// Both classes, head first.
    pub(super) const BOTH: [Class; 2] = [Class::Head, Class::Tail];
}

/// One value per [`Variant`].
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct PerVariant<T>(pub [T; 2]);

/// One value per [`Class`].
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct PerClass<T>(pub [T; 2]);

/// Indexing of a two-value table by its enum.
macro_rules! indexed_by {
    ($table:ident, $key:ident) => {
        impl<T> Index<$key> for $table<T> {
            type Output = T;
            #[inline]
            fn index(&self, k: $key) -> &T {
                &self.0[k as usize]
            }
        }

        impl<T> IndexMut<$key> for $table<T> {
            #[inline]
            fn index_mut(&mut self, k: $key) -> &mut T {
                &mut self.0[k as usize]
            }
        }
    };
}

indexed_by!(PerVariant, Variant);
indexed_by!(PerClass, Class);

/// The candidate points for a hand-over between r's leg `r_leg` and s's leg `s_leg`, written
/// to `out` best first ([`points::candidates`]; [`points::zoned_candidates`] when either
/// robot is bound to a zone: only nodes both zones contain).
#[inline]
pub(super) fn meeting_points(
    sc: &Scenario,
    (r, s): (RobotIdx, RobotIdx),
    r_leg: [Option<NodeId>; 2],
    s_leg: [Option<NodeId>; 2],
    out: &mut Vec<NodeId>,
) {
    if sc.robots[r].zone.is_none() && sc.robots[s].zone.is_none() {
        points::candidates(sc, r_leg[0], r_leg[1], s_leg[0], s_leg[1], out);
    } else {
        points::zoned_candidates(sc, (r, s), r_leg, s_leg, out);
    }
}

/// The two halves of a hand-over of m from robot `from` to robot `to` at `x`.
pub(super) fn transfer_pair(
    sc: &Scenario,
    m: ItemIdx,
    from: RobotIdx,
    to: RobotIdx,
    x: NodeId,
) -> (Action, Action) {
    let dur = sc.params.transfer_duration;
    let send = Action {
        id: 0,
        kind: ActionKind::TransferSend,
        item: Some(m),
        partner: Some(to),
        link: NEW_LINK,
        loc: Some(x),
        dur,
        carried: false,
    };
    let recv = Action {
        kind: ActionKind::TransferReceive,
        partner: Some(from),
        ..send
    };
    (send, recv)
}

/// `seq` with `a` inserted after position `i` and `b` after position `j` (`i <= j`), into `out`.
#[inline]
pub(super) fn insert_two(
    out: &mut Vec<Action>,
    seq: &[Action],
    i: usize,
    a: Action,
    j: usize,
    b: Action,
) {
    out.clear();
    out.extend_from_slice(&seq[..=i]);
    out.push(a);
    out.extend_from_slice(&seq[i + 1..=j]);
    out.push(b);
    out.extend_from_slice(&seq[j + 1..]);
}

/// r's plan `rs` for "s delivers": the send after action `k`, the release `q` dropped.
pub(super) fn r_sending(out: &mut Vec<Action>, rs: &[Action], k: usize, q: usize, send: Action) {
    out.clear();
    out.extend_from_slice(&rs[..=k]);
    out.push(send);
    out.extend(
        rs[k + 1..]
            .iter()
            .enumerate()
            .filter(|(i, _)| k + 1 + i != q)
            .map(|(_, a)| *a),
    );
}

/// r's plan `rs` for "s retrieves": the acquisition `p` dropped, the receive after action `k`.
pub(super) fn r_receiving(out: &mut Vec<Action>, rs: &[Action], p: usize, k: usize, recv: Action) {
    out.clear();
    out.extend_from_slice(&rs[..p]);
    out.extend_from_slice(&rs[p + 1..=k]);
    out.push(recv);
    out.extend_from_slice(&rs[k + 1..]);
}
