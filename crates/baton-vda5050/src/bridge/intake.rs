//! Incoming messages. Each is checked on its own (see the [`super`] module docs); the states
//! among them are applied in batches: the states already waiting behind the one that woke the
//! bridge go to the engine in one call, so a burst (a fleet's vehicles publish on the same
//! tick) costs one engine round trip and one store commit, not one per vehicle. A batch holds
//! one state per vehicle (a second one waits for the next batch: it is read against what the
//! first one changed), and connection and factsheet messages, and broker events, are handled
//! in their place in the stream, after the states before them.

use super::apply;
use super::lenient::without_known_defects;
use super::net::Net;
use super::stats::Count;
use super::Bridge;
use crate::messages::{parse_topic, Connection, Factsheet, State, Topic};
use std::time::Instant;
use tokio::sync::mpsc;

/// Most states applied in one engine call.
const MAX_STATES: usize = 64;

/// Most messages taken from the queue at once (the bridge then looks at plan revisions and
/// its clock before taking more).
const MAX_BURST: usize = 512;

/// A message that passed the checks.
enum Admitted {
    State(usize, State),
    Connection(usize, Connection),
    Factsheet(usize, Factsheet),
}

/// A state waiting in a batch: the vehicle, the message, when it arrived.
type Waiting = (usize, State, Instant);

impl Bridge {
    /// Handles `first` and the messages already queued behind it (at most [`MAX_BURST`]).
    pub(super) async fn on_burst(&mut self, first: Net, rx: &mut mpsc::Receiver<Net>) {
        let mut batch: Vec<Waiting> = Vec::new();
        let mut next = Some(first);
        let mut taken = 0;
        while let Some(net) = next.take() {
            taken += 1;
            match net {
                Net::Msg(t, payload, at) => match self.admit(&t, &payload) {
                    Some(Admitted::State(i, st)) => {
                        if batch.len() >= MAX_STATES || batch.iter().any(|(j, _, _)| *j == i) {
                            self.on_states(std::mem::take(&mut batch)).await;
                        }
                        self.cars[i].log_failures(&st);
                        batch.push((i, st, at));
                    }
                    Some(Admitted::Connection(i, c)) => {
                        self.on_states(std::mem::take(&mut batch)).await;
                        self.on_connection(i, c).await;
                    }
                    Some(Admitted::Factsheet(i, f)) => {
                        self.on_states(std::mem::take(&mut batch)).await;
                        self.on_factsheet(i, &f).await;
                    }
                    None => {}
                },
                Net::Up => {
                    self.on_states(std::mem::take(&mut batch)).await;
                    self.on_up().await;
                }
                Net::Down(why) => {
                    self.on_states(std::mem::take(&mut batch)).await;
                    self.on_down(why).await;
                }
            }
            if taken < MAX_BURST {
                next = rx.try_recv().ok();
            }
        }
        self.on_states(batch).await;
    }

    /// Checks an incoming message (see the module docs): `None` when it is refused (counted
    /// and logged).
    fn admit(&mut self, t: &str, payload: &[u8]) -> Option<Admitted> {
        let (iface, mf, serial, kind) = parse_topic(t)?;
        let Some(&i) = self
            .by_topic
            .get(&(iface.clone(), mf.clone(), serial.clone()))
        else {
            let known = self
                .cars
                .iter()
                .any(|c| c.cfg.serial == serial && c.cfg.interface == iface);
            let c = if known {
                Count::WrongManufacturer
            } else {
                Count::UnknownVehicle
            };
            let why = format!("{t}: no robot of the fleet is {mf}/{serial} on {iface}");
            return self.refuse(c, why);
        };
        let v: serde_json::Value = match serde_json::from_slice(payload) {
            Ok(v) => v,
            Err(e) => return self.refuse(Count::NotJson, format!("{t}: not JSON: {e}")),
        };
        if let Err(why) = self.schemas.validate(kind, &v) {
            if !self
                .schemas
                .is_valid(kind, &without_known_defects(kind, &v))
            {
                let why = format!("{t}: breaks the {} schema: {}", kind.name(), why.join("; "));
                return self.refuse(Count::Schema, why);
            }
        }
        let header = (
            v.get("manufacturer").and_then(|x| x.as_str()),
            v.get("serialNumber").and_then(|x| x.as_str()),
        );
        if header != (Some(mf.as_str()), Some(serial.as_str())) {
            let why = format!(
                "{t}: the header names {:?}/{:?}, not the topic's vehicle",
                header.0, header.1
            );
            return self.refuse(Count::WrongManufacturer, why);
        }
        let parsed = match kind {
            Topic::State => serde_json::from_value::<State>(v).map(|st| self.fresh(i, st)),
            Topic::Connection => {
                serde_json::from_value::<Connection>(v).map(|c| Some(Admitted::Connection(i, c)))
            }
            Topic::Factsheet => {
                serde_json::from_value::<Factsheet>(v).map(|f| Some(Admitted::Factsheet(i, f)))
            }
            _ => Ok(None),
        };
        parsed.unwrap_or_else(|e| self.refuse(Count::Schema, format!("{t}: {e}")))
    }

    /// State `st` of car `i`, if its `headerId` is above the last one seen (and then the last).
    fn fresh(&mut self, i: usize, st: State) -> Option<Admitted> {
        let car = &mut self.cars[i];
        if let Some(last) = car.last_header {
            if st.header.header_id <= last {
                let why = format!(
                    "{}: state headerId {} is not above {last}",
                    car.cfg.robot, st.header.header_id
                );
                return self.refuse(Count::StaleHeader, why);
            }
        }
        car.last_header = Some(st.header.header_id);
        Some(Admitted::State(i, st))
    }

    fn refuse<T>(&self, c: Count, why: String) -> Option<T> {
        self.stats.refuse(c, why);
        None
    }

    /// Applies a batch of states (one per vehicle) in one engine call, then takes in what
    /// each came to and sends what follows from it.
    async fn on_states(&mut self, batch: Vec<Waiting>) {
        if batch.is_empty() {
            return;
        }
        let speedup = self.engine.clock.speedup();
        let jobs: Vec<apply::Job> = batch
            .iter()
            .map(|(i, st, _)| {
                let car = &self.cars[*i];
                let age = crate::timestamp::parse(&st.header.timestamp)
                    .and_then(|t| std::time::SystemTime::now().duration_since(t).ok())
                    .map_or(0.0, |d| d.as_secs_f64().min(super::MAX_AGE) * speedup);
                apply::Job {
                    age,
                    robot: car.robot,
                    state: st.clone(),
                    book: car.book.clone(),
                    reported: car.reported.clone(),
                    fatal_before: car.fatal,
                }
            })
            .collect();
        let outs = match self
            .engine
            .run(move |ctx| Ok(apply::states(ctx, jobs)))
            .await
        {
            Ok(o) => o,
            Err(e) => return tracing::warn!("vda5050: states not applied: {}", e.message),
        };
        for ((i, st, at), out) in batch.into_iter().zip(outs) {
            match out {
                Ok(out) => self.take_in(i, st, out).await,
                Err(e) => tracing::warn!("vda5050: state not applied: {}", e.message),
            }
            self.stats.took(at.elapsed().as_secs_f64());
        }
    }

    /// Takes in what applying state `st` of car `i` came to, and sends what follows.
    async fn take_in(&mut self, i: usize, st: State, out: apply::Outcome) {
        self.stats.bump(Count::StatesApplied);
        let car = &mut self.cars[i];
        car.absorb(st, &out);
        let robot = car.cfg.robot.clone();
        let fatal = car.fatal;
        self.stats.vehicle(&robot, |s| {
            s.states += 1;
            s.fatal = fatal;
        });
        if let Some(why) = out.refused {
            self.stats.refuse(Count::ReportRefused, why);
        }
        for (recv, pick, until) in out.handovers {
            if let Some(c) = self.cars.iter_mut().find(|c| c.robot == recv) {
                c.reported.free = Some((pick.node, until));
                c.reported.pending.push(pick);
            }
        }
        self.drive_views(out.views, &*out.map, out.now).await;
    }
}
