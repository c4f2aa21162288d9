//! One vehicle as the bridge knows it, and what to send it when its plan or state changes.

use super::apply;
use crate::config::{FleetConfig, Vehicle};
use crate::encode::{self, Kind};
use crate::messages::{ActionStatus, Header, InstantActions, Order, State, Topic};
use crate::orders::{Decision, OrderBook, Progress, SentNode};
use crate::reports::{plan_id, Reported};
use crate::route::{self, Stop};
use crate::strays::{self, Cancelled};
use baton::map::{Map, NodeId};
use baton_server::wire::PlanView;
use std::time::{Duration, Instant};

/// How long a vehicle may take to show an order (or update) it was sent, or to finish a
/// `cancelOrder`, before the bridge sends it again (or, for a cancel, goes on without it).
pub const RESEND_AFTER: Duration = Duration::from_secs(3);

/// How long after a `cancelOrder` is over the vehicle is watched before anything new is sent:
/// a pick dispatched just before the cancel shows itself (as `INITIALIZING`) within a tick of
/// the vehicle's, and must be seen to be undone (see [`crate::strays`]).
pub const SETTLE: Duration = Duration::from_millis(500);

/// How long an undo order may take before the bridge goes on without it.
pub const UNDO_GIVE_UP: Duration = Duration::from_secs(60);

/// A message to publish.
#[derive(Clone, Debug)]
pub enum Outgoing {
    /// An order or order update.
    Order(Order),
    /// Instant actions.
    Instant(InstantActions),
}

impl Outgoing {
    /// Its topic.
    pub fn topic(&self) -> Topic {
        match self {
            Outgoing::Order(_) => Topic::Order,
            Outgoing::Instant(_) => Topic::InstantActions,
        }
    }
}

/// One vehicle.
#[derive(Debug)]
pub struct Car {
    /// Its configuration.
    pub cfg: Vehicle,
    /// Its robot index in the server.
    pub robot: usize,
    /// What it has been sent.
    pub book: OrderBook,
    /// What has been reported of it.
    pub reported: Reported,
    /// Its last state (none yet: nothing is sent before the vehicle says where it is).
    pub state: Option<State>,
    /// The last state `headerId` (`None` after an `ONLINE`: a restarted vehicle counts anew).
    pub last_header: Option<u32>,
    /// A FATAL error is active: it is out of service.
    pub fatal: bool,
    /// The last `connection` state it published, if any.
    pub connection: Option<crate::messages::ConnectionState>,
    /// A `cancelOrder` is out: its action id and when it was sent.
    pub cancel: Option<(String, Instant)>,
    /// When the vehicle was first seen to have done the pending cancel.
    cancel_done: Option<Instant>,
    /// The released actions of the last cancelled order, checked for strays once it is over.
    cancelled: Vec<Cancelled>,
    /// An undo order is out (see [`crate::strays`]): its action ids and when it was sent.
    undo: Option<(Vec<String>, Instant)>,
    /// Since when a cancel waits for the actions of the node the vehicle just reached.
    defer_since: Option<Instant>,
    /// The last order message sent, when, and whether the vehicle has shown it.
    pub last_order: Option<(Order, Instant, bool)>,
    /// `startPause` sent and not undone.
    pub paused: bool,
    /// The plan was active when last seen (a decommission cancels the current order).
    pub active: bool,
    /// The plan revision last turned into orders.
    pub revision: u64,
    /// Baton's actions the vehicle reported failed (logged once each).
    pub failed: std::collections::HashSet<String>,
    /// Its plan has a stop waiting for a time (an item's window), which only the clock clears.
    timed: bool,
    /// Next `headerId` per topic Baton publishes (order, instantActions).
    headers: [u32; 2],
    /// Instant actions sent (their ids are numbered).
    instants: u64,
    /// A boot id, unique per bridge start, so order ids never repeat across restarts.
    boot: String,
}

impl Car {
    /// A vehicle not heard from yet.
    pub fn new(cfg: Vehicle, robot: usize, boot: &str) -> Car {
        Car {
            cfg,
            robot,
            book: OrderBook::default(),
            reported: Reported::default(),
            state: None,
            last_header: None,
            fatal: false,
            connection: None,
            cancel: None,
            cancel_done: None,
            cancelled: Vec::new(),
            undo: None,
            defer_since: None,
            last_order: None,
            paused: false,
            active: true,
            revision: 0,
            failed: Default::default(),
            timed: false,
            headers: [0, 0],
            instants: 0,
            boot: boot.to_string(),
        }
    }

    fn header(&mut self, t: Topic) -> Header {
        let k = usize::from(t != Topic::Order);
        let id = self.headers[k];
        self.headers[k] = id.wrapping_add(1);
        Header::new(id, self.cfg.manufacturer.clone(), self.cfg.serial.clone())
    }

    /// An instant action of `kind`.
    pub fn instant(&mut self, kind: &str) -> (String, Outgoing) {
        self.instants += 1;
        let id = format!("{kind}.{}.{}", self.boot, self.instants);
        let h = self.header(Topic::InstantActions);
        (id.clone(), Outgoing::Instant(encode::instant(h, kind, &id)))
    }

    /// Whether a `cancelOrder` is out and not over. It is over once the vehicle reports it
    /// finished or failed, nothing of Baton's runs on it, and [`SETTLE`] has passed since; or
    /// when the vehicle has not answered it for twice [`RESEND_AFTER`].
    fn cancel_pending(&mut self) -> bool {
        let Some((id, sent)) = &self.cancel else {
            return false;
        };
        let answered = self.state.as_ref().is_some_and(|st| {
            st.action_states.iter().any(|a| {
                &a.action_id == id
                    && matches!(
                        a.action_status,
                        ActionStatus::Finished | ActionStatus::Failed
                    )
            })
        });
        if !answered {
            return sent.elapsed() <= RESEND_AFTER * 2;
        }
        if self.working() {
            return true;
        }
        self.cancel_done.get_or_insert_with(Instant::now).elapsed() < SETTLE
    }

    /// Whether an undo order is out and not over (each of its actions finished or failed, or
    /// out for [`UNDO_GIVE_UP`]); a lost one is sent again.
    fn undo_pending(&mut self, out: &mut Vec<Outgoing>) -> bool {
        let Some((ids, sent)) = &self.undo else {
            return false;
        };
        let ended = |id: &String| {
            self.state.as_ref().is_some_and(|st| {
                st.action_states.iter().any(|a| {
                    &a.action_id == id
                        && matches!(
                            a.action_status,
                            ActionStatus::Finished | ActionStatus::Failed
                        )
                })
            })
        };
        if ids.iter().all(ended) || sent.elapsed() > UNDO_GIVE_UP {
            self.undo = None;
            return false;
        }
        self.resend_if_lost(out);
        true
    }

    /// Sends the order that undoes the strays of the cancelled order, if there are any
    /// (see [`crate::strays`]).
    fn undo_strays(&mut self, map: &dyn Map, fleet: &FleetConfig) -> Option<Outgoing> {
        let cancelled = std::mem::take(&mut self.cancelled);
        let st = self.state.as_ref()?;
        let at = self.vehicle_node(map);
        let begun = &self.reported.begun;
        let found = strays::strays(&cancelled, st, &|id| begun.contains_key(&id), at);
        let at = at?;
        if found.is_empty() {
            return None;
        }
        tracing::warn!(
            "vda5050: {}: undoing {:?} at {}: finished after their order was cancelled, not recorded",
            self.cfg.robot,
            found.iter().map(|c| c.vda_id.as_str()).collect::<Vec<_>>(),
            map.name(at)
        );
        let nodes = strays::undo_nodes(&found, at);
        let id = format!(
            "{}.{}.{}",
            self.cfg.robot,
            self.boot,
            self.book.orders_made + 1
        );
        let mut msg = self.order_msg(&id, 0, &nodes, Kind::New, map, fleet);
        strays::rename_undo(&mut msg);
        let ids = msg
            .nodes
            .iter()
            .flat_map(|n| n.actions.iter().map(|a| a.action_id.clone()))
            .collect();
        self.book.orders_made += 1;
        self.book.order_id = None;
        self.book.nodes.clear();
        self.undo = Some((ids, Instant::now()));
        Some(self.sent(msg))
    }

    /// Whether the vehicle stands on the node it reached last with Baton's actions there
    /// waiting to start: it is about to begin them, and a cancel now would cross them (see
    /// [`crate::strays`]). For at most [`RESEND_AFTER`] from when this was first seen.
    fn about_to_work(&mut self) -> bool {
        let order_no = self.book.orders_made;
        let waiting_here = self.state.as_ref().is_some_and(|st| {
            !st.driving
                && self.book.nodes.iter().any(|n| {
                    n.released
                        && n.seq == st.last_node_sequence_id
                        && n.actions.iter().any(|a| {
                            let id = crate::reports::action_id(a.plan_id, order_no);
                            st.action_states.iter().any(|s| {
                                s.action_id == id && s.action_status == ActionStatus::Waiting
                            })
                        })
                })
        });
        if !waiting_here {
            self.defer_since = None;
            return false;
        }
        self.defer_since.get_or_insert_with(Instant::now).elapsed() < RESEND_AFTER
    }

    /// The vehicle's progress in the current order. Its `lastNodeSequenceId` counts only when
    /// the order has a node of that sequence id and name: a vehicle that has just taken a new
    /// order may still report the last node of the one before.
    fn progress(&self, map: &dyn Map) -> Progress {
        let Some(st) = &self.state else {
            return Progress {
                last_seq: None,
                driving: false,
                finished: false,
            };
        };
        let ours = self
            .last_order
            .as_ref()
            .map(|(o, _, _)| o.order_id.as_str());
        let current = ours == Some(st.order_id.as_str()) && self.book.order_id.is_some();
        let busy = st.action_states.iter().any(|a| {
            plan_id(&a.action_id).is_some()
                && matches!(
                    a.action_status,
                    ActionStatus::Waiting | ActionStatus::Initializing | ActionStatus::Running
                )
        });
        let all_sent = self
            .last_order
            .as_ref()
            .is_some_and(|(o, _, _)| o.order_update_id == st.order_update_id);
        // Where it is, read as the report reads it (its position may be a node ahead).
        let spot = crate::reports::spot(st, map, &self.book);
        let known = spot.is_some_and(|sp| {
            self.book
                .nodes
                .iter()
                .any(|n| n.seq == sp.seq && n.node == sp.node)
        });
        Progress {
            last_seq: spot.filter(|_| current && known).map(|sp| sp.seq),
            driving: spot.map_or(st.driving, |sp| sp.on_edge),
            finished: current && all_sent && st.node_states.is_empty() && !st.driving && !busy,
        }
    }

    /// Whether the clock alone can change what to send: a cancel or an order not yet shown
    /// by the vehicle (resent after [`RESEND_AFTER`]), or a stop waiting for a time. Plan
    /// changes reach the bridge as revisions and states; the periodic check is for these.
    pub fn needs_tick(&self) -> bool {
        self.timed
            || self.cancel.is_some()
            || self.undo.is_some()
            || self.last_order.as_ref().is_some_and(|(_, _, shown)| !shown)
    }

    /// Logs, once each, Baton's actions the vehicle reports failed, with its errors and load.
    pub fn log_failures(&mut self, st: &State) {
        for a in &st.action_states {
            if a.action_status != ActionStatus::Failed
                || plan_id(&a.action_id).is_none()
                || !self.failed.insert(a.action_id.clone())
            {
                continue;
            }
            let errors: Vec<String> = st
                .errors
                .iter()
                .map(|e| {
                    format!(
                        "{}: {}",
                        e.error_type,
                        e.error_description.as_deref().unwrap_or("")
                    )
                })
                .collect();
            tracing::warn!(
                "vda5050: {}: action {} failed: {} (errors: {errors:?}; loads: {:?})",
                self.cfg.robot,
                a.action_id,
                a.result_description.as_deref().unwrap_or("no reason given"),
                st.loads.as_ref().map(Vec::len)
            );
        }
    }

    /// Takes in what applying state `st` came to.
    pub fn absorb(&mut self, st: State, out: &apply::Outcome) {
        self.state = Some(st);
        self.fatal = out.fatal;
        for (id, t) in &out.begun {
            self.reported.begun.insert(*id, *t);
        }
        self.reported
            .pending
            .retain(|p| !out.picked.contains(&p.plan_id));
        self.reported.mismatch = out.mismatch.clone();
        self.reported.last_applied = out.now;
        if out.free.is_some() {
            self.reported.free = out.free;
        }
    }

    /// Whether one of Baton's actions is under way on the vehicle.
    fn working(&self) -> bool {
        self.state.as_ref().is_some_and(|st| {
            st.action_states.iter().any(|a| {
                plan_id(&a.action_id).is_some()
                    && matches!(
                        a.action_status,
                        ActionStatus::Initializing | ActionStatus::Running
                    )
            })
        })
    }

    /// Whether the vehicle stands away from its last node (by more than the nodes' allowed
    /// deviation).
    fn off_node(&self, map: &dyn Map, fleet: &FleetConfig) -> bool {
        let (Some(st), Some(v)) = (&self.state, self.vehicle_node(map)) else {
            return false;
        };
        let Some(p) = &st.agv_position else {
            return false;
        };
        let (x, y) = map.coords(v);
        (p.x - x).hypot(p.y - y) > fleet.allowed_deviation.max(0.05)
    }

    /// The node the vehicle last reported, if it is one of the map's.
    fn vehicle_node(&self, map: &dyn Map) -> Option<NodeId> {
        map.node(&self.state.as_ref()?.last_node_id)
    }

    /// What to send after the plan (or the clock, or the vehicle's state) changed.
    pub fn drive(
        &mut self,
        plan: &PlanView,
        map: &dyn Map,
        fleet: &FleetConfig,
        now: f64,
    ) -> Result<Vec<Outgoing>, route::RouteError> {
        let mut out = Vec::new();
        if self.state.is_none() || self.cancel_pending() || self.undo_pending(&mut out) {
            return Ok(out);
        }
        if self.cancel.take().is_some() {
            self.cancel_done = None;
            if let Some(undo) = self.undo_strays(map, fleet) {
                out.push(undo);
                return Ok(out);
            }
        }
        if plan.paused != self.paused {
            let kind = if plan.paused {
                "startPause"
            } else {
                "stopPause"
            };
            out.push(self.instant(kind).1);
            self.paused = plan.paused;
        }
        let was_active = std::mem::replace(&mut self.active, plan.active && plan.alive);
        if was_active && !self.active && self.book.order_id.is_some() {
            // Decommissioned or dead: stop the current order; a new one carries what is left.
            return Ok(self.cancel_order(out));
        }
        let mut stops = route::stops(plan, map, &self.reported.pending, now)?;
        self.timed = stops
            .iter()
            .flat_map(|s| &s.actions)
            .any(|a| matches!(a.hold, Some(route::Hold::Until(_))));
        let progress = self.progress(map);
        if self.book.order_id.is_none() || progress.finished {
            self.lead_from_vehicle(&mut stops, map, fleet);
        }
        let begun = &self.reported.begun;
        let d = self
            .book
            .decide(&stops, &|id| begun.contains_key(&id), progress);
        self.log_decision(&d, &stops, progress, map);
        match &d {
            Decision::Nothing => self.resend_if_lost(&mut out),
            // A pick or drop under way is not cut short: the cancel waits for it (the
            // server counts a begun action as done), and for those about to start.
            Decision::Cancel if self.working() || self.about_to_work() => {}
            Decision::Cancel => return Ok(self.cancel_order(out)),
            Decision::New(nodes) => {
                let id = format!(
                    "{}.{}.{}",
                    self.cfg.robot,
                    self.boot,
                    self.book.orders_made + 1
                );
                let msg = self.order_msg(&id, 0, nodes, Kind::New, map, fleet);
                self.book.sent(&d);
                self.book.order_id = Some(id);
                out.push(self.sent(msg));
            }
            Decision::Update(nodes) => {
                let id = self.book.order_id.clone().unwrap_or_default();
                let update = self.book.update_id + 1;
                let msg = self.order_msg(&id, update, nodes, Kind::Update, map, fleet);
                self.book.sent(&d);
                out.push(self.sent(msg));
            }
        }
        Ok(out)
    }

    /// What was decided and why, at debug level (`RUST_LOG=baton_vda5050=debug`).
    fn log_decision(&self, d: &Decision, stops: &[Stop], progress: Progress, map: &dyn Map) {
        if *d == Decision::Nothing || !tracing::enabled!(tracing::Level::DEBUG) {
            return;
        }
        let ids = |a: &[crate::route::StopAction]| a.iter().map(|a| a.plan_id).collect::<Vec<_>>();
        let plan: Vec<_> = stops
            .iter()
            .map(|s| (map.name(s.node), ids(&s.actions)))
            .collect();
        let st = self.state.as_ref();
        tracing::debug!(
            "vda5050: {}: {d:?} (progress {progress:?}, state order {:?}/{:?}, stops {plan:?})",
            self.cfg.robot,
            st.map(|s| s.order_id.clone()),
            st.map(|s| s.last_node_sequence_id),
        );
        if *d == Decision::Cancel {
            let base: Vec<_> = self
                .book
                .nodes
                .iter()
                .filter(|n| n.released)
                .map(|n| (n.seq, map.name(n.node), n.arrival, ids(&n.actions)))
                .collect();
            tracing::debug!("vda5050: {}: the base was {base:?}", self.cfg.robot);
        }
    }

    /// A new order starts where the vehicle says it is: the path from there to the plan's
    /// first stop goes first (they differ only when the server refused a report). A vehicle
    /// that stopped between nodes (a `cancelOrder` while driving) is sent back onto its last
    /// node first, and work on the first node is done after it: the order's first node (no
    /// position, so trivially reached, and no actions) is followed by the same node with its
    /// position and its actions.
    fn lead_from_vehicle(&self, stops: &mut Vec<Stop>, map: &dyn Map, fleet: &FleetConfig) {
        let (Some(v), Some(first)) = (self.vehicle_node(map), stops.first().map(|s| s.node)) else {
            return;
        };
        // Actions on a new order's first node are not started by every vehicle (the one of
        // `vda-5050-lib` leaves them waiting, as on a stitching node it stands on): they go on
        // the same node again, after it.
        let work_here = stops.first().is_some_and(|s| !s.actions.is_empty());
        if self.off_node(map, fleet) || (v == first && work_here) {
            stops.insert(
                0,
                Stop {
                    node: v,
                    actions: Vec::new(),
                },
            );
            if v == first {
                return;
            }
        }
        if v == first {
            return;
        }
        let path = map.path(v, first);
        if path.len() < 2 {
            return;
        }
        let lead: Vec<Stop> = path[..path.len() - 1]
            .iter()
            .map(|&node| Stop {
                node,
                actions: Vec::new(),
            })
            .collect();
        stops.splice(0..0, lead);
    }

    fn order_msg(
        &mut self,
        id: &str,
        update: u32,
        nodes: &[SentNode],
        kind: Kind,
        map: &dyn Map,
        fleet: &FleetConfig,
    ) -> Order {
        let h = self.header(Topic::Order);
        let order_no = if kind == Kind::New {
            self.book.orders_made + 1
        } else {
            self.book.orders_made
        };
        let spec = encode::OrderSpec {
            order_id: id,
            order_no,
            update_id: update,
            nodes,
            kind,
        };
        encode::order(
            h,
            &spec,
            &encode::Target {
                map,
                fleet,
                vehicle: &self.cfg,
            },
        )
    }

    fn sent(&mut self, msg: Order) -> Outgoing {
        self.last_order = Some((msg.clone(), Instant::now(), false));
        Outgoing::Order(msg)
    }

    fn cancel_order(&mut self, mut out: Vec<Outgoing>) -> Vec<Outgoing> {
        let (id, msg) = self.instant("cancelOrder");
        self.cancel = Some((id, Instant::now()));
        self.cancelled = strays::cancelled(&self.book.nodes, self.book.orders_made);
        self.book.sent(&Decision::Cancel);
        self.book.nodes.clear();
        self.last_order = None;
        out.push(msg);
        out
    }

    /// The last order again, if the vehicle has not shown it for [`RESEND_AFTER`] (lost on
    /// the way, or sent while the broker was away). The same ids: a vehicle that has it
    /// ignores it (VDA 5050 section 6.6.4.3).
    fn resend_if_lost(&mut self, out: &mut Vec<Outgoing>) {
        let Some(st) = &self.state else { return };
        let Some((msg, at, shown)) = &mut self.last_order else {
            return;
        };
        if st.order_id == msg.order_id && st.order_update_id >= msg.order_update_id {
            *shown = true;
            return;
        }
        if at.elapsed() < RESEND_AFTER || rejected(st, &msg.order_id) {
            return;
        }
        // Sent again under a new headerId (one per message sent), the same order ids.
        let Some(o) = self.resend() else { return };
        out.push(o);
    }

    /// Every order again (after the broker came back).
    pub fn resend(&mut self) -> Option<Outgoing> {
        let h = self.header(Topic::Order);
        let (msg, at, _) = self.last_order.as_mut()?;
        *at = Instant::now();
        msg.header = h;
        Some(Outgoing::Order(msg.clone()))
    }
}

/// Whether the vehicle reports an error about order `id` (rejected: sending it again would
/// not help; the next re-plan sends a new one).
pub fn rejected(st: &State, id: &str) -> bool {
    st.errors.iter().any(|e| {
        e.error_references.as_ref().is_some_and(|refs| {
            refs.iter()
                .any(|r| r.reference_key == "orderId" && r.reference_value == id)
        })
    })
}

#[cfg(test)]
#[path = "car_tests.rs"]
mod tests;
