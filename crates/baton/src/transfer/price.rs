//! Pricing one built candidate ([`Search::consider`]): the floors' lower bound first
//! (**Floors**), then the evaluator's region walk with the best so far as its cutoff
//! (**Cutoff**), and the candidate kept if it beats its class's best.

use super::bounds::Bound;
use super::candidates::{Class, Variant};
use super::search::Search;
use super::TransferScratch;
use crate::moves::{capacity_ok, Evaluator};

impl Search<'_> {
    /// Prices the candidate in `ws.r_seq` / `ws.s_seq` (s's capacity already checked) of
    /// variant `v` and keeps it if best of its class `c`; `fixed` is its distance, transfer
    /// and fixed-cost terms (priced).
    pub(super) fn consider(
        &mut self,
        ev: &mut Evaluator,
        ws: &mut TransferScratch,
        v: Variant,
        c: Class,
        fixed: f64,
    ) {
        if self.joint && !capacity_ok(self.sc, self.r, &ws.r_seq) {
            return;
        }
        let changed = [(self.r, ws.r_seq.as_slice()), (self.s, ws.s_seq.as_slice())];
        if self.on(Bound::Floors) {
            if let Some(f) = self.floors[v] {
                let cutoff = self.cutoff(c);
                if ev.exceeds_from_floors(self.sc, self.sched, &changed, f, fixed, cutoff) {
                    return;
                }
            }
        }
        if let Some(delta) = ev.delta_below(self.sc, self.sched, &changed, self.cutoff(c)) {
            if delta.0 < self.best[c] {
                self.best[c] = delta.0;
                ws.best_r[c].clone_from(&ws.r_seq);
                ws.best_s[c].clone_from(&ws.s_seq);
            }
        }
    }

    /// The cost a pricing may stop at: the class's best so far, or ∞ with **Cutoff** off.
    #[inline]
    fn cutoff(&self, c: Class) -> f64 {
        if self.on(Bound::Cutoff) {
            self.best[c]
        } else {
            f64::INFINITY
        }
    }
}
