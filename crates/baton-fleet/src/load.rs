//! The load benchmark (`baton bench load`): a server on loopback with a real store, 80 simulated
//! robots driving the paper's 30×30 grid over HTTP at a high speed-up, and clients posting
//! requests at a target rate while the set of live items (accepted, not yet settled) is held
//! near a target (240, as in the paper's largest experiment). It measures requests per second
//! sustained, the share accepted, and the latency of `POST /api/v1/requests` as the client sees
//! it (planning and the durable commit included), then reopens the store and checks that every
//! acknowledged request is in it.
//!
//! Bounded in count and in time, and loopback only: it binds 127.0.0.1 and talks to nothing
//! else.

//!
//! Start reading at [`run_load`]: it starts the rig (server, fleet, client), runs the sampler
//! and the request clients, collects the totals, stops the rig, checks durability, reports.

use crate::fleet::{get_json, run_fleet, FleetError, FleetOptions, RobotOutcome, SimRobot};
use baton::model::Scenario;
use baton::units::Time;
use baton_server::engine::EngineTimes;
use baton_server::store::Store;
use baton_server::wire::{NewRequest, RequestList, Stats, Window};
use baton_server::{Durability, Options, Server};
use rand::{Rng, SeedableRng};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::watch;
use tokio::task::JoinHandle;

/// The error type of a run: whatever stopped the server, the fleet or the store.
type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// Settings of one benchmark run.
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// Simulated robots.
    pub robots: usize,
    /// Live items to hold the run near.
    pub live_target: usize,
    /// Requests per second to offer.
    pub rate: f64,
    /// Wall-clock seconds of measurement (after warm-up).
    pub seconds: f64,
    /// Wall-clock seconds of warm-up (requests sent, not measured).
    pub warmup: f64,
    /// At most this many requests in all.
    pub max_requests: usize,
    /// Server seconds per wall second.
    pub speedup: f64,
    /// Concurrent request clients.
    pub clients: usize,
    /// Data folder (a fresh store is made in it).
    pub data_dir: PathBuf,
    /// Commit durability.
    pub durability: Durability,
    /// Seed of the request draws.
    pub seed: u64,
    /// Plan with transfers (the paper's auction) or insertions only.
    pub transfers: bool,
}

impl LoadOptions {
    /// The benchmark: 80 robots, ~240 live items, 120 requests/s offered for 30 s.
    pub fn standard(data_dir: PathBuf) -> LoadOptions {
        LoadOptions {
            robots: 80,
            live_target: 240,
            rate: 120.0,
            seconds: 30.0,
            warmup: 10.0,
            max_requests: 20_000,
            speedup: 1000.0,
            clients: 16,
            data_dir,
            durability: Durability::Full,
            seed: 1,
            transfers: true,
        }
    }
}

/// What a run measured.
#[derive(Clone, Debug, Default)]
pub struct LoadReport {
    /// Requests answered in the measured window.
    pub answered: usize,
    /// Of which accepted.
    pub accepted: usize,
    /// Requests that failed (transport or 5xx).
    pub errors: usize,
    /// Measured wall seconds.
    pub seconds: f64,
    /// Answered requests per second.
    pub rate: f64,
    /// Accept latency percentiles, milliseconds.
    pub p50_ms: f64,
    /// 99th percentile.
    pub p99_ms: f64,
    /// Largest.
    pub max_ms: f64,
    /// Live items, mean over the measured window (sampled).
    pub live_mean: f64,
    /// Live items, least and most seen in the measured window.
    pub live_min: usize,
    /// Most.
    pub live_max: usize,
    /// Items delivered during the run (all of it).
    pub delivered: usize,
    /// Requests acknowledged in the whole run.
    pub acknowledged: usize,
    /// Of those, found in the store after reopening it.
    pub durable: usize,
    /// Robots, live target, offered rate, speed-up (for the table).
    pub setup: String,
    /// Where the engine thread's time went over the whole run (warm-up included).
    pub engine: EngineTimes,
    /// Mean server seconds from request to delivery, over the items delivered.
    pub in_system: f64,
    /// Hand-overs per delivered item.
    pub handovers: f64,
    /// Mean server seconds by which a delivery came after the time planned when it was
    /// accepted (negative: sooner).
    pub slip: f64,
    /// Transfer halves done by the fleet, and the mean server seconds a robot stood at the
    /// meeting point for its partner per half.
    pub halves: (usize, f64),
}

/// The paper's grid with `robots` robots (stations, capacity 3, budget 5 blocks), at one block
/// per minute expressed in seconds.
pub fn grid_scenario(robots: usize, seed: u64) -> Scenario {
    let spec = baton_sim::generate::GridSpec::paper(0, robots);
    let mut sc = baton_sim::generate::paper_grid(&spec, seed);
    for r in &mut sc.robots {
        r.speed = 1.0 / 60.0;
    }
    sc.params.k_late = 50.0 / 60.0;
    sc
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// Runs the benchmark (see the module docs).
///
/// # Errors
/// The server or the fleet could not start.
pub async fn run_load(o: &LoadOptions) -> Result<LoadReport, BoxError> {
    let rig = start_rig(o).await?;
    let tally = Arc::new(Tally::default());
    let sampler = spawn_sampler(&rig, Arc::clone(&tally));
    let start = Instant::now();
    let measure_from = start + Duration::from_secs_f64(o.warmup);
    let end = measure_from + Duration::from_secs_f64(o.seconds);
    let mut clients = Vec::new();
    for index in 0..o.clients {
        let pace = Pace {
            index,
            per_second: o.rate / o.clients as f64,
            end,
            live_cap: o.live_target,
            max_requests: o.max_requests,
            seed: o.seed * 1000 + index as u64,
        };
        clients.push(tokio::spawn(request_client(
            rig.link(),
            Arc::clone(&rig.names),
            Arc::clone(&tally),
            pace,
        )));
    }
    for c in clients {
        let _ = c.await;
    }
    let totals = server_totals(&rig.link(), &tally).await?;
    let db = rig.opts.db_path();
    let stopped = rig.stop(sampler).await;

    let answers = tally.answers.lock().map(|v| v.clone()).unwrap_or_default();
    let measured: Vec<&Answer> = answers
        .iter()
        .filter(|a| a.at >= measure_from && a.at <= end)
        .collect();
    let samples = tally.samples.lock().map(|v| v.clone()).unwrap_or_default();
    let live_in: Vec<usize> = samples
        .iter()
        .filter(|s| s.0 >= measure_from && s.0 <= end)
        .map(|s| s.1)
        .collect();
    let acked = tally.acked.lock().map(|v| v.clone()).unwrap_or_default();
    let durable = count_durable(&db, &acked).await?;
    Ok(report(
        o,
        &measured,
        &live_in,
        &totals,
        stopped,
        acked.len(),
        durable,
    ))
}

/// The server on loopback with the simulated fleet driving it, and the HTTP client the
/// request clients share.
struct Rig {
    server: Server,
    opts: Options,
    /// Node names of the map (requests are drawn between them).
    names: Arc<Vec<String>>,
    base: String,
    operator: String,
    client: reqwest::Client,
    stop_tx: watch::Sender<bool>,
    stop_rx: watch::Receiver<bool>,
    serving: JoinHandle<std::io::Result<()>>,
    fleet: JoinHandle<Result<Vec<RobotOutcome>, FleetError>>,
}

/// What a client needs to talk to the server: the HTTP client, the base URL and the operator
/// token.
#[derive(Clone)]
struct Link {
    client: reqwest::Client,
    base: String,
    operator: String,
}

/// Opens a fresh store for the paper's grid, serves it on loopback and starts the fleet.
async fn start_rig(o: &LoadOptions) -> Result<Rig, BoxError> {
    let sc = grid_scenario(o.robots, o.seed);
    let nodes = sc.map.len() as u32;
    let names: Vec<String> = (0..nodes).map(|n| sc.map.name(n)).collect();
    let mut opts = Options::new(&o.data_dir, sc);
    opts.settings.speedup = o.speedup;
    // Thresholds in server seconds: generous against wall-clock jitter at this speed-up.
    opts.settings.planner.dead_timeout = Time(5.0 * o.speedup);
    opts.settings.planner.delay_threshold = Time(2.0 * o.speedup);
    opts.durability = o.durability;
    opts.settings.planner.auction.transfers = o.transfers;
    let server = Server::open(opts.clone())?;
    let operator = server.secrets.operator.clone().unwrap_or_default();
    let robots: Vec<SimRobot> = server
        .secrets
        .robots
        .iter()
        .map(|(id, token)| SimRobot {
            id: id.clone(),
            token: token.clone(),
        })
        .collect();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
    let base = format!("http://{}", listener.local_addr()?);
    let (stop_tx, stop_rx) = watch::channel(false);
    let app = baton_server::app(server.engine.clone());
    let mut srv_stop = stop_rx.clone();
    let serving = tokio::spawn(baton_server::run(listener, app, async move {
        let _ = srv_stop.changed().await;
    }));
    let fleet = tokio::spawn(run_fleet(
        FleetOptions {
            server: base.clone(),
            robots,
            faults: Vec::new(),
            heartbeat: None,
            report_hops: false,
        },
        stop_rx.clone(),
    ));
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(o.clients * 2)
        .build()?;
    Ok(Rig {
        server,
        opts,
        names: Arc::new(names),
        base,
        operator,
        client,
        stop_tx,
        stop_rx,
        serving,
        fleet,
    })
}

/// What the rig left when it stopped: the engine's times and the fleet's hand-overs.
struct Stopped {
    engine: EngineTimes,
    /// Transfer halves the fleet did.
    halves: usize,
    /// Server seconds robots stood at meeting points for their partners, over all halves.
    waited: f64,
}

impl Rig {
    fn link(&self) -> Link {
        Link {
            client: self.client.clone(),
            base: self.base.clone(),
            operator: self.operator.clone(),
        }
    }

    /// Stops the sampler, the fleet, the listener and the engine, in that order.
    async fn stop(self, sampler: JoinHandle<()>) -> Stopped {
        let _ = self.stop_tx.send(true);
        let _ = sampler.await;
        let outs = self
            .fleet
            .await
            .ok()
            .and_then(Result::ok)
            .unwrap_or_default();
        let halves: usize = outs.iter().map(|o| o.handovers).sum();
        let waited: f64 = outs.iter().map(|o| o.handover_wait).sum();
        let _ = self.serving.await;
        let engine = self.server.engine.times();
        self.server.engine.stop();
        drop(self.server);
        Stopped {
            engine,
            halves,
            waited,
        }
    }
}

/// One answer to `POST /api/v1/requests` as a client saw it.
#[derive(Clone, Copy, Debug)]
struct Answer {
    /// When the answer came.
    at: Instant,
    /// Milliseconds from sending to the answer.
    ms: f64,
    /// 201 Created.
    accepted: bool,
    /// Transport error or a status other than 2xx.
    error: bool,
}

/// What the sampler and the request clients record, shared between their tasks.
#[derive(Default)]
struct Tally {
    /// Live items, as last sampled from the server's counters.
    live: AtomicUsize,
    /// Requests sent so far, by all clients.
    sent: AtomicUsize,
    /// (when, live items) every 100 ms.
    samples: Mutex<Vec<(Instant, usize)>>,
    answers: Mutex<Vec<Answer>>,
    /// Ids of the requests acknowledged.
    acked: Mutex<Vec<String>>,
    /// Delivery time planned when each request was accepted, by id.
    promised: Mutex<HashMap<String, f64>>,
}

/// Samples the live set from `GET /api/v1/stats` every 100 ms until the rig stops.
fn spawn_sampler(rig: &Rig, tally: Arc<Tally>) -> JoinHandle<()> {
    let link = rig.link();
    let mut stop = rig.stop_rx.clone();
    tokio::spawn(async move {
        loop {
            if let Ok(r) = link
                .client
                .get(format!("{}/api/v1/stats", link.base))
                .bearer_auth(&link.operator)
                .send()
                .await
            {
                if let Ok(s) = r.json::<Stats>().await {
                    tally.live.store(s.live, Ordering::Relaxed);
                    if let Ok(mut v) = tally.samples.lock() {
                        v.push((Instant::now(), s.live));
                    }
                }
            }
            tokio::select! {
                _ = tokio::time::sleep(Duration::from_millis(100)) => {}
                _ = stop.changed() => return,
            }
        }
    })
}

/// How one request client paces itself.
struct Pace {
    /// The client's number (in the idempotency keys).
    index: usize,
    /// Requests per second this client offers.
    per_second: f64,
    /// When to stop.
    end: Instant,
    /// Send nothing while the live set is at least this.
    live_cap: usize,
    /// All clients together send at most this many.
    max_requests: usize,
    /// Seed of its draws.
    seed: u64,
}

/// One request client: a Poisson process (exponential gaps, seeded), so together the clients
/// offer the rate as independent people would, not in lockstep bursts of one request per client.
async fn request_client(link: Link, names: Arc<Vec<String>>, tally: Arc<Tally>, pace: Pace) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(pace.seed);
    let mean_gap = 1.0 / pace.per_second.max(1e-6);
    let mut next = Instant::now();
    while Instant::now() < pace.end {
        let u: f64 = rng.gen_range(f64::EPSILON..1.0);
        next += Duration::from_secs_f64(-u.ln() * mean_gap);
        if let Some(d) = next.checked_duration_since(Instant::now()) {
            tokio::time::sleep(d).await;
        } else {
            next = Instant::now(); // behind: do not burst to catch up
        }
        if tally.live.load(Ordering::Relaxed) >= pace.live_cap {
            continue; // hold the live set near its target
        }
        let n = tally.sent.fetch_add(1, Ordering::Relaxed);
        if n >= pace.max_requests {
            break;
        }
        let (a, b) = loop {
            let a = rng.gen_range(0..names.len());
            let b = rng.gen_range(0..names.len());
            if a != b {
                break (a, b);
            }
        };
        let body = NewRequest {
            pickup: names[a].clone(),
            dropoff: names[b].clone(),
            earliest: None,
            latest: None,
            window: Window::Soft,
            size: None,
        };
        let key = format!("load-{}-{n}", pace.index);
        post_request(&link, &key, &body, &tally).await;
    }
}

/// Posts one request and records its answer (and, if accepted, its id and planned delivery).
async fn post_request(link: &Link, key: &str, body: &NewRequest, tally: &Tally) {
    let t0 = Instant::now();
    let res = link
        .client
        .post(format!("{}/api/v1/requests", link.base))
        .bearer_auth(&link.operator)
        .header("Idempotency-Key", key)
        .json(body)
        .send()
        .await;
    let ms = t0.elapsed().as_secs_f64() * 1000.0;
    let (ok, accepted, id) = match res {
        Ok(r) if r.status().is_success() => {
            let accepted = r.status() == reqwest::StatusCode::CREATED;
            let v: serde_json::Value = r.json().await.unwrap_or_default();
            if let (Some(id), Some(t)) = (v["id"].as_str(), v["delivery_time"].as_f64()) {
                if let Ok(mut p) = tally.promised.lock() {
                    p.insert(id.to_string(), t);
                }
            }
            (true, accepted, v["id"].as_str().map(str::to_string))
        }
        _ => (false, false, None),
    };
    if let Some(id) = id {
        if let Ok(mut v) = tally.acked.lock() {
            v.push(id);
        }
    }
    if let Ok(mut v) = tally.answers.lock() {
        v.push(Answer {
            at: Instant::now(),
            ms,
            accepted,
            error: !ok,
        });
    }
}

/// The server's view at the end of the run, read before the rig stops.
struct Totals {
    /// Items delivered during the run.
    delivered: usize,
    /// Server seconds from request to delivery, per delivered item.
    in_system: Vec<f64>,
    /// Hand-overs of the delivered items, summed.
    handovers: u32,
    /// Delivery time minus the time planned at acceptance, per delivered item.
    slips: Vec<f64>,
}

/// Reads the stats and the delivered requests.
async fn server_totals(link: &Link, tally: &Tally) -> Result<Totals, BoxError> {
    let (client, base, op) = (&link.client, &link.base, Some(link.operator.as_str()));
    let stats: Stats = get_json(client, &format!("{base}/api/v1/stats"), op).await?;
    let done: RequestList = get_json(
        client,
        &format!("{base}/api/v1/requests?status=delivered"),
        op,
    )
    .await?;
    let in_system: Vec<f64> = done
        .requests
        .iter()
        .filter_map(|v| v.delivery_time.map(|t| t - v.created))
        .collect();
    let handovers: u32 = done.requests.iter().map(|v| v.handovers).sum();
    let slips: Vec<f64> = {
        let p = tally.promised.lock().map(|p| p.clone()).unwrap_or_default();
        done.requests
            .iter()
            .filter_map(|v| Some(v.delivery_time? - p.get(&v.id)?))
            .collect()
    };
    Ok(Totals {
        delivered: stats.delivered,
        in_system,
        handovers,
        slips,
    })
}

/// Durability: reopens the store (the engine thread has stopped) and counts the acknowledged
/// requests whose answer it holds.
async fn count_durable(db: &Path, acked: &[String]) -> Result<usize, BoxError> {
    tokio::time::sleep(Duration::from_millis(200)).await;
    let store = Store::open(db, Durability::Normal)?;
    let stored: HashSet<String> = store
        .answers()?
        .into_iter()
        .filter_map(|a| {
            serde_json::from_str::<serde_json::Value>(&a.answer)
                .ok()
                .and_then(|v| v["id"].as_str().map(str::to_string))
        })
        .collect();
    Ok(acked.iter().filter(|id| stored.contains(*id)).count())
}

/// The report of a run from what was measured in the window and collected at the end.
fn report(
    o: &LoadOptions,
    measured: &[&Answer],
    live_in: &[usize],
    totals: &Totals,
    stopped: Stopped,
    acknowledged: usize,
    durable: usize,
) -> LoadReport {
    let mut ms: Vec<f64> = measured.iter().filter(|a| !a.error).map(|a| a.ms).collect();
    ms.sort_by(f64::total_cmp);
    let answered = ms.len();
    let delivered_n = totals.in_system.len().max(1) as f64;
    let halves = stopped.halves;
    LoadReport {
        answered,
        accepted: measured.iter().filter(|a| a.accepted).count(),
        errors: measured.iter().filter(|a| a.error).count(),
        seconds: o.seconds,
        rate: answered as f64 / o.seconds,
        p50_ms: percentile(&ms, 0.50),
        p99_ms: percentile(&ms, 0.99),
        max_ms: ms.last().copied().unwrap_or(0.0),
        live_mean: if live_in.is_empty() {
            0.0
        } else {
            live_in.iter().sum::<usize>() as f64 / live_in.len() as f64
        },
        live_min: live_in.iter().copied().min().unwrap_or(0),
        live_max: live_in.iter().copied().max().unwrap_or(0),
        delivered: totals.delivered,
        acknowledged,
        durable,
        engine: stopped.engine,
        in_system: totals.in_system.iter().sum::<f64>() / delivered_n,
        handovers: f64::from(totals.handovers) / delivered_n,
        halves: (halves, stopped.waited / halves.max(1) as f64),
        slip: totals.slips.iter().sum::<f64>() / totals.slips.len().max(1) as f64,
        setup: format!(
            "{} robots, live target {}, {} req/s offered by {} clients, speed-up {}×, {:?} sync, transfers {}",
            o.robots,
            o.live_target,
            o.rate,
            o.clients,
            o.speedup,
            o.durability,
            if o.transfers { "on" } else { "off" }
        ),
    }
}
