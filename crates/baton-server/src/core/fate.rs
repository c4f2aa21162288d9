//! Every change in an accepted request's fate is an event its owner sees: dropped by
//! re-planning (`request_dropped`), expected to miss its window (`request_late`, once per slip;
//! for a hard window this is the moment it can no longer be met, not the deadline), lost with a
//! dead robot (`item_lost`, from the planner), delivered, returned or cancelled (their own
//! events). After every op the core compares each live accepted request with what its owner was
//! last told ([`Core::note_fates`]).

use super::{Applied, Core};
use baton::model::ItemIdx;
use baton::online::ItemState;
use baton::schedule::ActionKind;
use std::collections::{BTreeMap, HashMap};

/// A planned delivery this much past the window's end counts as late (rounding noise aside).
const LATE_EPSILON: f64 = 1e-6;

/// What owners were told, per live accepted request.
#[derive(Clone, Debug, Default)]
pub(super) struct Fates {
    /// Live accepted requests, each with whether its owner was told it will be late.
    live: BTreeMap<ItemIdx, bool>,
    /// Requests looked at so far (newer ones are added on the next look).
    seen: usize,
}

impl Core {
    /// Planned delivery time of every planned item (one pass over the plans).
    fn planned_deliveries(&self) -> HashMap<ItemIdx, f64> {
        let mut out = HashMap::new();
        for p in &self.planner.schedule().plans {
            for (a, t) in p.actions.iter().zip(&p.times) {
                if a.kind == ActionKind::Deliver && !a.carried {
                    if let Some(m) = a.item {
                        out.insert(m, t.0);
                    }
                }
            }
        }
        out
    }

    /// Compares each live accepted request with what its owner was told, and says what
    /// changed (see the module docs).
    pub(super) fn note_fates(&mut self, t: f64, out: &mut Applied) {
        for m in self.fates.seen..self.reqs.len() {
            if self.reqs[m].answer.accepted {
                self.fates.live.insert(m, false);
            }
        }
        self.fates.seen = self.reqs.len();
        if self.fates.live.is_empty() {
            return;
        }
        let deliveries = self.planned_deliveries();
        let mut told = Vec::new();
        let mut ended = Vec::new();
        for (&m, &late_told) in &self.fates.live {
            match self.planner.item_state(m) {
                ItemState::Planned | ItemState::Held(_) => {
                    let Some(&at) = deliveries.get(&m) else {
                        continue;
                    };
                    let spec = &self.reqs[m].spec;
                    let late = at - spec.latest;
                    if late > LATE_EPSILON && !late_told {
                        let what = if spec.hard {
                            "its hard window can no longer be met: the earliest delivery planned is at"
                        } else {
                            "it is now expected at"
                        };
                        let why = format!(
                            "{what} {}, {} after the window closes",
                            self.time_text(at),
                            self.span_text(late)
                        );
                        told.push((m, true, Some(("request_late", why))));
                    } else if late <= LATE_EPSILON && late_told {
                        told.push((m, false, None));
                    }
                }
                ItemState::Rejected(why) => {
                    let why = format!(
                        "re-planning could no longer place it: {}",
                        self.reason_text(why)
                    );
                    told.push((m, late_told, Some(("request_dropped", why))));
                    ended.push(m);
                }
                ItemState::Returning(_) => {}
                ItemState::Delivered(_) | ItemState::Cancelled | ItemState::Lost(_) => {
                    ended.push(m)
                }
            }
        }
        for (m, late_told, event) in told {
            self.fates.live.insert(m, late_told);
            if let Some((kind, why)) = event {
                self.push_event(out, t, kind, None, Some(m), Some(why));
            }
        }
        for m in ended {
            self.fates.live.remove(&m);
        }
    }
}
