//! The slot graph and its forward pass: earliest times of a set of action sequences.
//!
//! Each sequence is a *slot*; its actions are nodes `off[k]..off[k + 1]`, in order. Node `g`
//! precedes `g + 1` of its slot by its duration plus the travel to it. A hand-over away from a
//! station ties its two halves into one moment: they are *mates*, and the smaller index stands
//! for both (its *representative*, [`SlotGraph::rep`]). At a station the item waits there
//! instead: the send has an edge to its receive (`t_receive ≥ t_send + send duration`). Every
//! node has bounds `[lo, hi]` and, for a slot's first node, an arrival time set by the caller.
//!
//! [`SlotGraph::forward`] times the representatives in topological order (Kahn), each at the
//! latest of its bounds' `lo` and the arrivals of both halves; a representative never reached
//! lies on a cycle — robots waiting on each other through hand-overs, a deadlock. The callers
//! fill the nodes ([`crate::stn`] whole plans, [`crate::delta`] a candidate's region) and check
//! each node as it is timed through the pass's `visit`.

use super::NONE;

/// How a node's departure to its successor is summed. Floating point is order-sensitive and
/// the two users have always summed in these orders, which the planner's results depend on to
/// the bit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum Departure {
    /// `(t + dur) + travel` ([`crate::stn::Stn::solve`]).
    #[default]
    AfterDuration,
    /// `t + (dur + travel)` (the region evaluation of [`crate::delta`]).
    AfterStep,
}

/// The nodes and edges of a set of sequences, and their times after [`SlotGraph::forward`].
/// Scratch space: reused, allocating only when a larger graph than any before is seen.
#[derive(Clone, Debug, Default)]
pub(crate) struct SlotGraph {
    /// Slot `k`'s nodes are `off[k]..off[k + 1]` (the last entry is the node count).
    pub off: Vec<usize>,
    /// Slot of each node.
    pub slot: Vec<u32>,
    /// Earliest and latest allowed time of each node.
    pub lo: Vec<f64>,
    /// See `lo`.
    pub hi: Vec<f64>,
    /// Latest arrival of each node from its predecessors seen so far (−∞ for none).
    pub arr: Vec<f64>,
    /// Time of each node, once the pass reached it.
    pub t: Vec<f64>,
    /// Duration of each node's action.
    pub dur: Vec<f64>,
    /// Travel time from each node to its successor on its slot.
    pub travel: Vec<f64>,
    /// Each half of a merged hand-over: its other half (`NONE` otherwise).
    pub mate: Vec<u32>,
    /// Each send at a station: its receive (`NONE` otherwise).
    pub after: Vec<u32>,
    indeg: Vec<u32>,
    stack: Vec<u32>,
    departure: Departure,
}

impl SlotGraph {
    /// Empties the graph for slots of lengths `lens`, with no ties and no station edges; `arr`
    /// is −∞ everywhere, the other node values are the caller's to set.
    pub fn reset(&mut self, lens: impl Iterator<Item = usize>, departure: Departure) {
        self.departure = departure;
        self.off.clear();
        self.slot.clear();
        let mut n = 0;
        for (k, len) in lens.enumerate() {
            self.off.push(n);
            n += len;
            self.slot.resize(n, k as u32);
        }
        self.off.push(n);
        for v in [
            &mut self.lo,
            &mut self.hi,
            &mut self.t,
            &mut self.dur,
            &mut self.travel,
        ] {
            v.clear();
            v.resize(n, 0.0);
        }
        self.arr.clear();
        self.arr.resize(n, f64::NEG_INFINITY);
        for v in [&mut self.mate, &mut self.after] {
            v.clear();
            v.resize(n, NONE);
        }
    }

    /// Number of nodes.
    #[inline]
    pub fn len(&self) -> usize {
        self.slot.len()
    }

    /// The node that stands for `g` in the pass: the smaller index of a merged pair.
    #[inline]
    pub fn rep(&self, g: usize) -> usize {
        let m = self.mate[g];
        if m != NONE && (m as usize) < g {
            m as usize
        } else {
            g
        }
    }

    /// Node `g`'s departure towards its successor on its slot, leaving at `t`.
    #[inline(always)]
    fn departure(&self, g: usize, t: f64) -> f64 {
        match self.departure {
            Departure::AfterDuration => t + self.dur[g] + self.travel[g],
            Departure::AfterStep => t + (self.dur[g] + self.travel[g]),
        }
    }

    /// Times every node in topological order (see the module docs). Each representative `r`
    /// is offered to `visit(graph, r, mate, t, hi)` before its time `t` is set (`mate` is its
    /// other half or `NONE`, `hi` the tighter upper bound of the two): an `Err` stops the pass
    /// and is returned. `Ok(false)` when some node is on a cycle (a deadlock).
    pub fn forward<E>(
        &mut self,
        mut visit: impl FnMut(&Self, usize, u32, f64, f64) -> Result<(), E>,
    ) -> Result<bool, E> {
        let n = self.len();
        self.indeg.clear();
        self.indeg.resize(n, 0);
        for g in 0..n {
            if g > self.off[self.slot[g] as usize] {
                let r = self.rep(g);
                self.indeg[r] += 1;
            }
            let w = self.after[g];
            if w != NONE {
                self.indeg[w as usize] += 1;
            }
        }
        self.stack.clear();
        let mut reps = 0;
        for g in 0..n {
            if self.rep(g) == g {
                reps += 1;
                if self.indeg[g] == 0 {
                    self.stack.push(g as u32);
                }
            }
        }
        let mut done = 0;
        while let Some(r) = self.stack.pop() {
            let r = r as usize;
            done += 1;
            let m = self.mate[r];
            let mut t = self.lo[r].max(self.arr[r]);
            let mut hi = self.hi[r];
            if m != NONE {
                let m = m as usize;
                t = t.max(self.lo[m]).max(self.arr[m]);
                hi = hi.min(self.hi[m]);
            }
            visit(self, r, m, t, hi)?;
            for g in [r, m as usize] {
                if g != NONE as usize {
                    self.t[g] = t;
                    self.release(g, t);
                }
            }
        }
        Ok(done == reps)
    }

    /// Node `g` is timed at `t`: its station receive and its successor learn their arrivals,
    /// and whichever has then no untimed predecessor left is ready.
    #[inline(always)]
    fn release(&mut self, g: usize, t: f64) {
        let w = self.after[g];
        if w != NONE {
            let w = w as usize;
            let ready = t + self.dur[g];
            if ready > self.arr[w] {
                self.arr[w] = ready;
            }
            self.ready_one_less(w);
        }
        // The successor on the same robot, if any, is the next node of its slot.
        if g + 1 < self.off[self.slot[g] as usize + 1] {
            let s = g + 1;
            let dep = self.departure(g, t);
            if dep > self.arr[s] {
                self.arr[s] = dep;
            }
            let rs = self.rep(s);
            self.ready_one_less(rs);
        }
    }

    /// One predecessor of representative `r` is timed.
    #[inline(always)]
    fn ready_one_less(&mut self, r: usize) {
        self.indeg[r] -= 1;
        if self.indeg[r] == 0 {
            self.stack.push(r as u32);
        }
    }
}
