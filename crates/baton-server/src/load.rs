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

use crate::fleet::{get_json, run_fleet, FleetOptions, SimRobot};
use crate::wire::{NewRequest, RequestList, Stats, Window};
use crate::{Durability, Options, Server};
use baton::model::Scenario;
use baton::units::Time;
use rand::{Rng, SeedableRng};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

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
    pub engine: crate::engine::EngineTimes,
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
pub async fn run_load(
    o: &LoadOptions,
) -> Result<LoadReport, Box<dyn std::error::Error + Send + Sync>> {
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
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let app = crate::app(server.engine.clone());
    let mut srv_stop = stop_rx.clone();
    let srv = tokio::spawn(crate::run(listener, app, async move {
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

    // Live set, sampled from the server's counters.
    let live = Arc::new(AtomicUsize::new(0));
    let samples: Arc<Mutex<Vec<(Instant, usize)>>> = Arc::default();
    let sampler = {
        let (client, base, op, live, samples, mut stop) = (
            client.clone(),
            base.clone(),
            operator.clone(),
            Arc::clone(&live),
            Arc::clone(&samples),
            stop_rx.clone(),
        );
        tokio::spawn(async move {
            loop {
                if let Ok(r) = client
                    .get(format!("{base}/api/v1/stats"))
                    .bearer_auth(&op)
                    .send()
                    .await
                {
                    if let Ok(s) = r.json::<Stats>().await {
                        live.store(s.live, Ordering::Relaxed);
                        if let Ok(mut v) = samples.lock() {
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
    };

    let start = Instant::now();
    let measure_from = start + Duration::from_secs_f64(o.warmup);
    let end = measure_from + Duration::from_secs_f64(o.seconds);
    let sent = Arc::new(AtomicUsize::new(0));
    type Lat = (Instant, f64, bool, bool); // when answered, ms, accepted, error
    let lats: Arc<Mutex<Vec<Lat>>> = Arc::default();
    let acked: Arc<Mutex<Vec<String>>> = Arc::default();
    // Delivery time planned when each request was accepted, by id.
    let promised: Arc<Mutex<std::collections::HashMap<String, f64>>> = Arc::default();
    let mut clients = Vec::new();
    let per_client = o.rate / o.clients as f64;
    for c in 0..o.clients {
        let (client, base, op) = (client.clone(), base.clone(), operator.clone());
        let promised = Arc::clone(&promised);
        let (live, sent, lats, acked, names) = (
            Arc::clone(&live),
            Arc::clone(&sent),
            Arc::clone(&lats),
            Arc::clone(&acked),
            names.clone(),
        );
        let (live_cap, max) = (o.live_target, o.max_requests);
        let mut rng = rand::rngs::StdRng::seed_from_u64(o.seed * 1000 + c as u64);
        clients.push(tokio::spawn(async move {
            // Each client is a Poisson process (exponential gaps, seeded), so together they
            // offer `rate` requests per second as independent people would, not in lockstep
            // bursts of one request per client.
            let mean_gap = 1.0 / per_client.max(1e-6);
            let mut next = Instant::now();
            while Instant::now() < end {
                let u: f64 = rng.gen_range(f64::EPSILON..1.0);
                next += Duration::from_secs_f64(-u.ln() * mean_gap);
                if let Some(d) = next.checked_duration_since(Instant::now()) {
                    tokio::time::sleep(d).await;
                } else {
                    next = Instant::now(); // behind: do not burst to catch up
                }
                if live.load(Ordering::Relaxed) >= live_cap {
                    continue; // hold the live set near its target
                }
                let n = sent.fetch_add(1, Ordering::Relaxed);
                if n >= max {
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
                let t0 = Instant::now();
                let res = client
                    .post(format!("{base}/api/v1/requests"))
                    .bearer_auth(&op)
                    .header("Idempotency-Key", format!("load-{c}-{n}"))
                    .json(&body)
                    .send()
                    .await;
                let ms = t0.elapsed().as_secs_f64() * 1000.0;
                let (ok, accepted, id) = match res {
                    Ok(r) if r.status().is_success() => {
                        let accepted = r.status() == reqwest::StatusCode::CREATED;
                        let v: serde_json::Value = r.json().await.unwrap_or_default();
                        if let (Some(id), Some(t)) = (v["id"].as_str(), v["delivery_time"].as_f64())
                        {
                            if let Ok(mut p) = promised.lock() {
                                p.insert(id.to_string(), t);
                            }
                        }
                        (true, accepted, v["id"].as_str().map(str::to_string))
                    }
                    _ => (false, false, None),
                };
                if let Some(id) = id {
                    if let Ok(mut v) = acked.lock() {
                        v.push(id);
                    }
                }
                if let Ok(mut v) = lats.lock() {
                    v.push((Instant::now(), ms, accepted, !ok));
                }
            }
        }));
    }
    for c in clients {
        let _ = c.await;
    }
    let stats: Stats = get_json(&client, &format!("{base}/api/v1/stats"), Some(&operator)).await?;
    let done: RequestList = get_json(
        &client,
        &format!("{base}/api/v1/requests?status=delivered"),
        Some(&operator),
    )
    .await?;
    let in_system: Vec<f64> = done
        .requests
        .iter()
        .filter_map(|v| v.delivery_time.map(|t| t - v.created))
        .collect();
    let handovers: u32 = done.requests.iter().map(|v| v.handovers).sum();
    let slips: Vec<f64> = {
        let p = promised.lock().map(|p| p.clone()).unwrap_or_default();
        done.requests
            .iter()
            .filter_map(|v| Some(v.delivery_time? - p.get(&v.id)?))
            .collect()
    };
    let _ = stop_tx.send(true);
    let _ = sampler.await;
    let outs = fleet.await.ok().and_then(Result::ok).unwrap_or_default();
    let halves: usize = outs.iter().map(|o| o.handovers).sum();
    let waited: f64 = outs.iter().map(|o| o.handover_wait).sum();
    let _ = srv.await;
    let engine_times = server.engine.times();
    server.engine.stop();
    drop(server);

    let lats = lats.lock().map(|v| v.clone()).unwrap_or_default();
    let window: Vec<&Lat> = lats
        .iter()
        .filter(|l| l.0 >= measure_from && l.0 <= end)
        .collect();
    let mut ms: Vec<f64> = window.iter().filter(|l| !l.3).map(|l| l.1).collect();
    ms.sort_by(f64::total_cmp);
    let samples = samples.lock().map(|v| v.clone()).unwrap_or_default();
    let live_in: Vec<usize> = samples
        .iter()
        .filter(|s| s.0 >= measure_from && s.0 <= end)
        .map(|s| s.1)
        .collect();
    let acked = acked.lock().map(|v| v.clone()).unwrap_or_default();

    // Durability: reopen the store (the engine thread has stopped) and look for every answer.
    tokio::time::sleep(Duration::from_millis(200)).await;
    let store = crate::store::Store::open(&opts.db_path(), Durability::Normal)?;
    let stored: std::collections::HashSet<String> = store
        .answers()?
        .into_iter()
        .filter_map(|a| {
            serde_json::from_str::<serde_json::Value>(&a.answer)
                .ok()
                .and_then(|v| v["id"].as_str().map(str::to_string))
        })
        .collect();
    let durable = acked.iter().filter(|id| stored.contains(*id)).count();

    let answered = ms.len();
    Ok(LoadReport {
        answered,
        accepted: window.iter().filter(|l| l.2).count(),
        errors: window.iter().filter(|l| l.3).count(),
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
        delivered: stats.delivered,
        acknowledged: acked.len(),
        durable,
        engine: engine_times,
        in_system: in_system.iter().sum::<f64>() / in_system.len().max(1) as f64,
        handovers: f64::from(handovers) / in_system.len().max(1) as f64,
        halves: (halves, waited / halves.max(1) as f64),
        slip: slips.iter().sum::<f64>() / slips.len().max(1) as f64,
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
    })
}
