//! The bridge at run time: one MQTT connection to the broker, one task that turns vehicles'
//! messages into engine calls and plan revisions into orders.
//!
//! - **In**: `state`, `connection` and `factsheet` of every interface the fleet uses (topic
//!   wildcards, so unknown vehicles are seen and counted). A message is checked in this order
//!   (each failure counted by [`Count`], logged with its reason, and ignored): JSON, the
//!   official schema, a known (interface, manufacturer, serial number), the header naming the
//!   same vehicle, a `headerId` above the last one (a vehicle's `ONLINE` resets it).
//! - **Out**: orders and instant actions, QoS 0, not retained, one `headerId` sequence per
//!   topic and vehicle; each validated against its schema before it goes.
//! - **Broker loss**: the client reconnects with back-off; meanwhile the robots are
//!   `Unreachable` (never declared dead for it), and on reconnection `Reachable` again, with
//!   every current order sent again (the same ids: a vehicle that has it ignores it).

mod apply;
mod car;
mod intake;
mod lenient;
mod net;
pub mod stats;

pub use car::{Car, Outgoing, RESEND_AFTER};
pub use stats::{Count, Stats, StatusView};

use net::{boot_id, poll, Net};

use crate::config::{Broker, FleetConfig};
use crate::messages::{topic, Connection, ConnectionState, Factsheet, Topic};
use crate::schema::Schemas;
use baton::map::Map;
use baton_server::ops::Op;
use baton_server::wire::PlanView;
use baton_server::Engine;
use rumqttc::{AsyncClient, MqttOptions, QoS};
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{mpsc, watch};

/// How the bridge runs.
#[derive(Clone, Debug)]
pub struct Options {
    /// The MQTT client id (default `baton-<boot>`).
    pub client_id: Option<String>,
    /// Wall time between the bridge's own checks (holds whose time came, resends, cancels).
    pub tick: Duration,
    /// MQTT keep-alive.
    pub keep_alive: Duration,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            client_id: None,
            tick: Duration::from_millis(500),
            keep_alive: Duration::from_secs(5),
        }
    }
}

/// Why the bridge could not start.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// A VDA 5050 robot of the fleet file is not a robot of the server.
    #[error("robots[].vda5050: robot {0:?} is not in the fleet the server runs")]
    UnknownRobot(String),
    /// The engine refused a call.
    #[error("the server refused: {0}")]
    Engine(String),
}

/// A running bridge.
pub struct Handle {
    /// Its counters and status.
    pub stats: Arc<Stats>,
    stop: watch::Sender<bool>,
    task: tokio::task::JoinHandle<()>,
}

impl Handle {
    /// Stops the bridge and waits for it.
    pub async fn stop(self) {
        let _ = self.stop.send(true);
        let _ = self.task.await;
    }
}

/// Longest a state's `timestamp` may lie in the past (wall seconds) and still date what it
/// shows; older, the clocks disagree and it is dated this much before its arrival.
const MAX_AGE: f64 = 2.0;

/// Largest MQTT packet sent or taken (an order of a long route is tens of KiB).
pub const MAX_PACKET: usize = 4 << 20;

/// Starts the bridge for the VDA 5050 robots of `fleet` on `broker`.
///
/// # Errors
/// A robot of `fleet` is not one of the server's.
pub async fn start(
    engine: Engine,
    fleet: FleetConfig,
    broker: Broker,
    opts: Options,
) -> Result<Handle, BridgeError> {
    let boot = boot_id();
    let robots: Vec<(String, Option<usize>)> = {
        let names: Vec<String> = fleet.vehicles.iter().map(|v| v.robot.clone()).collect();
        engine
            .call(move |ctx| {
                names
                    .into_iter()
                    .map(|n| {
                        let i = ctx.core.robot_index(&n);
                        (n, i)
                    })
                    .collect()
            })
            .await
            .map_err(|e| BridgeError::Engine(e.message))?
    };
    let mut cars = Vec::new();
    for (v, (name, idx)) in fleet.vehicles.iter().zip(robots) {
        let r = idx.ok_or(BridgeError::UnknownRobot(name))?;
        cars.push(Car::new(v.clone(), r, &boot));
    }
    let client_id = opts
        .client_id
        .clone()
        .unwrap_or_else(|| format!("baton-{boot}"));
    let mut mo = MqttOptions::new(client_id, broker.host.clone(), broker.port);
    mo.set_keep_alive(opts.keep_alive);
    mo.set_clean_session(true);
    // rumqttc refuses packets over 10 KiB by default, and drops the connection over one: an
    // order of a few dozen nodes is larger. Mosquitto's own limit is 256 MiB.
    mo.set_max_packet_size(MAX_PACKET, MAX_PACKET);
    if let Some((u, p)) = &broker.credentials {
        mo.set_credentials(u.clone(), p.clone());
    }
    if broker.tls {
        mo.set_transport(match &broker.ca {
            Some(ca) => rumqttc::Transport::tls(ca.clone(), None, None),
            None => rumqttc::Transport::tls_with_default_config(),
        });
    }
    let (client, eventloop) = AsyncClient::new(mo, 1024);
    let (tx, rx) = mpsc::channel(4096);
    tokio::spawn(poll(eventloop, tx));
    let stats = Arc::new(Stats::default());
    let (stop, stop_rx) = watch::channel(false);
    let b = Bridge {
        revisions: engine.revisions.clone(),
        engine,
        by_topic: cars
            .iter()
            .enumerate()
            .map(|(i, c)| {
                (
                    (
                        c.cfg.interface.clone(),
                        c.cfg.manufacturer.clone(),
                        c.cfg.serial.clone(),
                    ),
                    i,
                )
            })
            .collect(),
        cars,
        fleet,
        client,
        schemas: Arc::new(Schemas::new()),
        stats: stats.clone(),
        connected: false,
        was_connected: false,
    };
    let task = tokio::spawn(b.run(rx, stop_rx, opts.tick));
    Ok(Handle { stats, stop, task })
}

struct Bridge {
    engine: Engine,
    revisions: watch::Receiver<Arc<Vec<u64>>>,
    fleet: FleetConfig,
    cars: Vec<Car>,
    by_topic: HashMap<(String, String, String), usize>,
    client: AsyncClient,
    schemas: Arc<Schemas>,
    stats: Arc<Stats>,
    connected: bool,
    was_connected: bool,
}

impl Bridge {
    async fn run(
        mut self,
        mut rx: mpsc::Receiver<Net>,
        mut stop: watch::Receiver<bool>,
        tick: Duration,
    ) {
        let mut ticker = tokio::time::interval(tick);
        ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            tokio::select! {
                net = rx.recv() => match net {
                    Some(Net::Up) => self.on_up().await,
                    Some(Net::Down(why)) => self.on_down(why).await,
                    Some(net @ Net::Msg(..)) => self.on_burst(net, &mut rx).await,
                    None => return,
                },
                changed = self.revisions.changed() => {
                    if changed.is_err() { return; }
                    self.drive_changed().await;
                }
                _ = ticker.tick() => self.drive_all().await,
                _ = stop.changed() => return,
            }
        }
    }

    fn robot_ids(&self) -> Vec<String> {
        self.cars.iter().map(|c| c.cfg.robot.clone()).collect()
    }

    async fn on_up(&mut self) {
        self.connected = true;
        self.stats.set_connected(true);
        let mut ifaces: Vec<String> = self.cars.iter().map(|c| c.cfg.interface.clone()).collect();
        ifaces.sort();
        ifaces.dedup();
        for i in ifaces {
            for t in [Topic::State, Topic::Connection, Topic::Factsheet] {
                let filter = format!("{i}/{}/+/+/{}", crate::messages::MAJOR_VERSION, t.name());
                if let Err(e) = self.client.subscribe(filter, QoS::AtLeastOnce).await {
                    tracing::warn!("vda5050: subscribe failed: {e}");
                }
            }
        }
        if self.was_connected {
            let robots = self.robot_ids();
            let _ = self
                .engine
                .run(move |ctx| ctx.apply(Op::Reachable { robots }))
                .await;
            let msgs: Vec<(usize, Outgoing)> = self
                .cars
                .iter_mut()
                .enumerate()
                .filter_map(|(i, c)| c.resend().map(|m| (i, m)))
                .collect();
            for (i, m) in msgs {
                self.publish(i, m).await;
            }
        }
        self.was_connected = true;
        tracing::info!("vda5050: connected to the broker");
    }

    async fn on_down(&mut self, why: String) {
        if !self.connected && self.was_connected {
            return; // still down
        }
        tracing::warn!("vda5050: broker connection lost or refused: {why}");
        if self.connected {
            self.stats.bump(Count::BrokerLost);
            let robots = self.robot_ids();
            let _ = self
                .engine
                .run(move |ctx| ctx.apply(Op::Unreachable { robots }))
                .await;
        }
        self.connected = false;
        self.stats.set_connected(false);
    }

    async fn on_connection(&mut self, i: usize, c: Connection) {
        let robot = self.cars[i].cfg.robot.clone();
        let word = match c.connection_state {
            ConnectionState::Online => "ONLINE",
            ConnectionState::Offline => "OFFLINE",
            ConnectionState::ConnectionBroken => "CONNECTIONBROKEN",
        };
        let prev = self.cars[i].connection.replace(c.connection_state);
        self.stats
            .vehicle(&robot, |s| s.connection = Some(word.to_string()));
        if c.connection_state == ConnectionState::Online {
            self.cars[i].last_header = None;
        }
        let online = c.connection_state == ConnectionState::Online;
        if prev == Some(c.connection_state) || (prev.is_none() && online) {
            return;
        }
        let kind = match c.connection_state {
            ConnectionState::Online => "connection_online",
            ConnectionState::Offline => "connection_offline",
            ConnectionState::ConnectionBroken => "connection_broken",
        };
        let detail = format!("the vehicle's connection is {word}; it is judged by its state messages and the dead timeout");
        let op = Op::Observe {
            robot,
            kind: kind.to_string(),
            detail,
        };
        let _ = self.engine.run(move |ctx| ctx.apply(op)).await;
    }

    async fn on_factsheet(&mut self, i: usize, f: &Factsheet) {
        let robot = self.cars[i].cfg.robot.clone();
        let r = self.cars[i].robot;
        let (speed, capacity) = match self
            .engine
            .call(move |ctx| {
                let rb = &ctx.core.planner().scenario().robots[r];
                (rb.speed, rb.capacity)
            })
            .await
        {
            Ok(x) => x,
            Err(_) => return,
        };
        if let Some(why) = crate::factsheet::mismatch(f, speed, capacity) {
            let op = Op::Observe {
                robot: robot.clone(),
                kind: "factsheet_mismatch".into(),
                detail: why.clone(),
            };
            let _ = self.engine.run(move |ctx| ctx.apply(op)).await;
            self.stats.refuse(
                Count::FactsheetMismatch,
                format!("{robot}: factsheet: {why}"),
            );
        }
    }

    /// Orders for the plans in `views` that are VDA 5050 robots'.
    async fn drive_views(&mut self, views: Vec<(usize, PlanView)>, map: &dyn Map, now: f64) {
        for (r, plan) in views {
            let Some(i) = self.cars.iter().position(|c| c.robot == r) else {
                continue;
            };
            self.cars[i].revision = plan.revision;
            match self.cars[i].drive(&plan, map, &self.fleet, now) {
                Ok(msgs) => {
                    for m in msgs {
                        self.publish(i, m).await;
                    }
                }
                Err(e) => tracing::warn!("vda5050: no order for {}: {e}", self.cars[i].cfg.robot),
            }
            let c = &self.cars[i];
            let (oid, uid) = (c.book.order_id.clone(), c.book.update_id);
            self.stats.vehicle(&c.cfg.robot.clone(), |s| {
                s.order_id = oid;
                s.order_update_id = uid;
            });
        }
    }

    /// Orders for the robots whose plan revision grew.
    async fn drive_changed(&mut self) {
        let revs = self.revisions.borrow_and_update().clone();
        let robots: Vec<usize> = self
            .cars
            .iter()
            .filter(|c| revs.get(c.robot).is_some_and(|&rv| rv != c.revision))
            .map(|c| c.robot)
            .collect();
        if !robots.is_empty() {
            self.drive_robots(robots).await;
        }
    }

    /// Orders for the robots the clock may have changed something for (holds whose time
    /// came, resends, cancels: [`Car::needs_tick`]).
    async fn drive_all(&mut self) {
        let robots: Vec<usize> = self
            .cars
            .iter()
            .filter(|c| c.needs_tick())
            .map(|c| c.robot)
            .collect();
        if !robots.is_empty() {
            self.drive_robots(robots).await;
        }
    }

    async fn drive_robots(&mut self, robots: Vec<usize>) {
        let got = self
            .engine
            .call(move |ctx| {
                let map = ctx.core.planner().scenario().map.clone();
                (apply::views(ctx, robots), map, ctx.now())
            })
            .await;
        if let Ok((views, map, now)) = got {
            self.drive_views(views, &*map, now).await;
        }
    }

    /// Validates and publishes one message to car `i`.
    async fn publish(&mut self, i: usize, m: Outgoing) {
        let c = &self.cars[i].cfg;
        let t = m.topic();
        let value = match &m {
            Outgoing::Order(o) => serde_json::to_value(o),
            Outgoing::Instant(a) => serde_json::to_value(a),
        };
        let Ok(value) = value else { return };
        if let Err(why) = self.schemas.validate(t, &value) {
            self.stats.refuse(
                Count::OutgoingInvalid,
                format!("{} to {}: {}", t.name(), c.robot, why.join("; ")),
            );
        }
        let name = topic(&c.interface, &c.manufacturer, &c.serial, t);
        let qos = if t.qos() == 1 {
            QoS::AtLeastOnce
        } else {
            QoS::AtMostOnce
        };
        match self
            .client
            .publish(name, qos, t.retained(), value.to_string())
            .await
        {
            Ok(()) => self.stats.bump(Count::Published),
            Err(e) => tracing::warn!("vda5050: publish failed: {e}"),
        }
    }
}
