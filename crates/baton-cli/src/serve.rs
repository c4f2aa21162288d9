//! `baton serve`: the fleet server (HTTP API v1, SQLite store in a data folder). `--demo` adds
//! the built-in office floor, a simulated fleet driving against the same API in this process,
//! and a stream of demo requests, so deliveries start at once.

use crate::Outcome;
use anyhow::{bail, Context};
use baton::units::Time;
use baton_fleet::fleet::{run_fleet, FleetOptions, SimRobot};
use baton_server::ratelimit::{Rate, RateLimiter};
use baton_server::starting::StartGate;
use baton_server::wire::{NewRequest, Window};
use baton_server::{Durability, NetLimits, Options, RateLimits, Server};
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

/// `baton serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// The built-in office floor with four simulated robots and demo requests.
    #[arg(long)]
    pub demo: bool,
    /// Map file: a `baton-scenario/1` map object, a whole scenario (its map and params), or an
    /// Open-RMF navigation graph (`.yaml`; its chargers' robots are the fleet unless --fleet).
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,
    /// Fleet file: `{"params": …, "robots": [...]}` with robots as in `baton-scenario/1`.
    #[arg(long, value_name = "FILE")]
    pub fleet: Option<PathBuf>,
    /// Data folder (store, secrets files).
    #[arg(long, value_name = "DIR", default_value = "baton-data")]
    pub data: PathBuf,
    /// Store file (default DIR/baton.db).
    #[arg(long, value_name = "PATH")]
    pub db: Option<PathBuf>,
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub addr: String,
    /// Server seconds per wall second, for a new store (default 1; 5 with --demo).
    #[arg(long)]
    pub speedup: Option<f64>,
    /// A robot this many server seconds late on its next action is delayed (new store; default
    /// 30).
    #[arg(long)]
    pub delay_threshold: Option<f64>,
    /// A robot silent this many server seconds is dead (new store; default 60).
    #[arg(long)]
    pub dead_timeout: Option<f64>,
    /// Admission limit (new store): a request is rejected at once while this many accepted
    /// requests per working robot wait for their pickup, or `none` (default 25; see
    /// docs/server.md, "Admission").
    #[arg(long, value_name = "N|none")]
    pub max_waiting: Option<String>,
    /// Commit durability: `full` survives power loss, `normal` survives a killed process.
    #[arg(long, default_value = "full", value_parser = ["full", "normal"])]
    pub sync: String,
    /// Plan with insertions only, no transfer bids (new store).
    #[arg(long)]
    pub no_transfers: bool,
    /// Which planned items get transfer bids at each request (new store): `touched` (the
    /// pairs of robots the request changed; bounded work) or `all` (the paper's rule).
    #[arg(long, value_enum, default_value = "touched")]
    pub transfer_scope: crate::simulate::Scope,
    /// With --demo: server seconds between demo requests (0: none).
    #[arg(long, default_value_t = 30.0)]
    pub demo_every: f64,
    /// Wall seconds a request's head may take to arrive (from the connection's start, or from
    /// its first byte on a kept-alive connection); then the connection is closed.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub header_timeout: f64,
    /// Wall seconds a request's body may take to arrive after its head (then 408).
    #[arg(long, value_name = "S", default_value_t = 30.0)]
    pub body_timeout: f64,
    /// Wall seconds a kept-alive connection may stay idle before it is closed.
    #[arg(long, value_name = "S", default_value_t = 60.0)]
    pub idle_timeout: f64,
    /// Connections served at once; beyond it new ones wait up to 1 s, then get a 503.
    #[arg(long, value_name = "N", default_value_t = 1024)]
    pub max_connections: usize,
    /// On SIGINT/SIGTERM, wall seconds open connections (event streams, long-polls) may take
    /// to finish before they are closed (at most 4, so the server exits within 5 s).
    #[arg(long, value_name = "S", default_value_t = 3.0)]
    pub shutdown_grace: f64,
    /// Calls per second for each robot token, as RATE/BURST, RATE (burst 2×RATE) or `off`.
    #[arg(long, value_name = "RATE[/BURST]|off", default_value = "100/200")]
    pub rate_robot: String,
    /// Calls per second for each person's key.
    #[arg(long, value_name = "RATE[/BURST]|off", default_value = "10/50")]
    pub rate_person: String,
    /// Calls per second for the operator token.
    #[arg(long, value_name = "RATE[/BURST]|off", default_value = "500/1000")]
    pub rate_operator: String,
    /// Calls per second from each client address without a valid credential (public routes,
    /// missing or wrong keys).
    #[arg(long, value_name = "RATE[/BURST]|off", default_value = "50/200")]
    pub rate_anonymous: String,
    /// Drive the fleet file's VDA 5050 robots (those with a `vda5050` object) as their master
    /// control over MQTT: `mqtt://HOST[:PORT]`, or `mqtts://…` for TLS (docs/vda5050.md).
    #[arg(long, value_name = "URL")]
    pub vda5050: Option<String>,
    /// The broker's user name and password, one per line (default: the environment variables
    /// BATON_VDA5050_USERNAME and BATON_VDA5050_PASSWORD, if set).
    #[arg(long, value_name = "FILE")]
    pub vda5050_credentials: Option<PathBuf>,
    /// With an `mqtts://` broker: a PEM file of the certificate authorities to trust for the
    /// broker's certificate, instead of the system's (a plant's own CA).
    #[arg(long, value_name = "FILE")]
    pub vda5050_ca: Option<PathBuf>,
}

/// Longest `--shutdown-grace`: with the demo's and the engine's own share, the process exits
/// within 5 s of the signal.
const MOST_GRACE: f64 = 4.0;

/// The connection limits and rate limits the flags give.
fn limits(a: &ServeArgs) -> anyhow::Result<(NetLimits, RateLimits)> {
    let secs = |v: f64, name: &str| -> anyhow::Result<Duration> {
        if !(v.is_finite() && v > 0.0 && v <= 86_400.0) {
            bail!("{name} must be a number of seconds > 0 and at most 86400, not {v}");
        }
        Ok(Duration::from_secs_f64(v))
    };
    if !(a.shutdown_grace.is_finite() && (0.0..=MOST_GRACE).contains(&a.shutdown_grace)) {
        bail!(
            "--shutdown-grace must be a number of seconds from 0 to {MOST_GRACE}, not {}",
            a.shutdown_grace
        );
    }
    if a.max_connections == 0 {
        bail!("--max-connections must be at least 1");
    }
    let net = NetLimits {
        header_timeout: secs(a.header_timeout, "--header-timeout")?,
        body_timeout: secs(a.body_timeout, "--body-timeout")?,
        idle_timeout: secs(a.idle_timeout, "--idle-timeout")?,
        max_connections: a.max_connections,
        shutdown_grace: Duration::from_secs_f64(a.shutdown_grace),
        ..NetLimits::default()
    };
    let rate = |text: &str, name: &str| {
        Rate::parse_limit(text).map_err(|e| anyhow::anyhow!("{name}: {e}"))
    };
    let rates = RateLimits {
        robot: rate(&a.rate_robot, "--rate-robot")?,
        person: rate(&a.rate_person, "--rate-person")?,
        operator: rate(&a.rate_operator, "--rate-operator")?,
        anonymous: rate(&a.rate_anonymous, "--rate-anonymous")?,
    };
    Ok((net, rates))
}

fn read(path: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

/// The map file's text as `setup::scenario` reads it, and the fleet to use when no `--fleet`
/// is given: an Open-RMF navigation graph (`.yaml`) is imported (docs/formats.md, Open-RMF),
/// with a robot at each charger that names one; other files are read as they are, no robots.
fn map_file(path: &Path) -> anyhow::Result<(String, String)> {
    if !crate::import_rmf::is_yaml(path) {
        return Ok((read(path)?, r#"{"robots": []}"#.to_string()));
    }
    let (sc, _) = crate::import_rmf::load_rmf(path, &Default::default())?;
    let text = baton::format::write_scenario(&sc);
    let doc: serde_json::Value = serde_json::from_str(&text)?;
    let fleet = serde_json::json!({ "robots": doc["robots"] });
    Ok((text, fleet.to_string()))
}

impl ServeArgs {
    /// The store file: `--db`, or `baton.db` in the data folder (as [`Options::db_path`], read
    /// before the options are made).
    fn db_path(&self) -> PathBuf {
        self.db
            .clone()
            .unwrap_or_else(|| self.data.join("baton.db"))
    }
}

/// With neither `--map` nor `--demo`: the scenario of the store already in the data folder, so
/// a restart needs only `--data` (and `--db`); an error that says what to give when there is
/// none. The scenario is only read here (read-only: no migration, no lock), and the store keeps
/// its own either way.
fn stored_scenario(a: &ServeArgs) -> anyhow::Result<baton::model::Scenario> {
    let db = a.db_path();
    let missing = || {
        anyhow::anyhow!(
            "no store in {}: give --map FILE (and usually --fleet FILE) to make one, or --demo",
            db.display()
        )
    };
    if !db.exists() {
        return Err(missing());
    }
    // Read only: the server opens it for writing (locked, migrated) once this has found it.
    let text = baton_server::store::Store::peek_meta(&db, "scenario")
        .with_context(|| format!("cannot read the store {}", db.display()))?
        .ok_or_else(missing)?;
    baton::format::read_scenario(&text)
        .map_err(|e| anyhow::anyhow!("the store {} holds a bad scenario: {e}", db.display()))
}

/// `--delay-threshold` when not given, server seconds.
const DEFAULT_DELAY_THRESHOLD: f64 = 30.0;
/// `--dead-timeout` when not given, server seconds.
const DEFAULT_DEAD_TIMEOUT: f64 = 60.0;

/// Whether the data folder holds a store made with `--demo` (the demo writes its person's key
/// beside the store on every start).
fn is_demo_store(a: &ServeArgs) -> bool {
    a.db_path().exists() && a.data.join(DEMO_KEY_FILE).exists()
}

/// Runs `baton serve`.
pub fn run(a: ServeArgs) -> Outcome {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    crate::server_io::init_logging();
    let out = rt.block_on(serve(a));
    // Tasks still running (a client's request cut by the shutdown) are dropped, not waited for.
    rt.shutdown_timeout(Duration::from_millis(200));
    out
}

async fn serve(mut a: ServeArgs) -> Outcome {
    let fleet_text = a.fleet.as_deref().map(read).transpose()?;
    if !a.demo && a.map.is_none() && a.fleet.is_none() && is_demo_store(&a) {
        // Restarted with only `--data`: without its simulated fleet a demo store's robots
        // fall silent, are declared dead and their items lost.
        eprintln!(
            "baton serve: note: {} is a demo store (it has {DEMO_KEY_FILE}): its simulated robots and requests run again, as with --demo",
            a.data.display()
        );
        a.demo = true;
    }
    let scenario = match (&a.map, &a.fleet) {
        (Some(m), f) => {
            let (map_text, own_fleet) = map_file(m)?;
            let fleet = match f {
                Some(f) => read(f)?,
                None => own_fleet,
            };
            baton_server::setup::scenario(&map_text, &fleet)?
        }
        (None, Some(f)) if a.demo => {
            baton_server::setup::scenario(baton_server::setup::OFFICE_MAP, &read(f)?)?
        }
        (None, None) if a.demo => baton_server::setup::demo_scenario(),
        _ => stored_scenario(&a)?,
    };
    // Defaults for a new store; given on a restart, they only draw a note (`ignored_settings`).
    let delay_threshold = a.delay_threshold.unwrap_or(DEFAULT_DELAY_THRESHOLD);
    let dead_timeout = a.dead_timeout.unwrap_or(DEFAULT_DEAD_TIMEOUT);
    for (v, name) in [
        (delay_threshold, "--delay-threshold"),
        (dead_timeout, "--dead-timeout"),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{name} must be a number of seconds > 0");
        }
    }
    let max_waiting = a.max_waiting.as_deref().map(max_waiting).transpose()?;
    let (net, rates) = limits(&a)?;
    // Signal handlers first: a signal that arrives while the store opens is not lost.
    let mut signals = Signals::new()?;
    let mut o = Options::new(&a.data, scenario);
    o.db = a.db.clone();
    o.settings.speedup = a.speedup.unwrap_or(if a.demo { 5.0 } else { 1.0 });
    if !(o.settings.speedup.is_finite() && o.settings.speedup > 0.0) {
        bail!("--speedup must be a number > 0");
    }
    o.settings.planner.delay_threshold = Time(delay_threshold);
    o.settings.planner.dead_timeout = Time(dead_timeout);
    o.settings.planner.auction.transfers = !a.no_transfers;
    o.settings.planner.transfer_scope = a.transfer_scope.into();
    if let Some(limit) = max_waiting {
        o.settings.planner.max_waiting_per_robot = limit;
    }
    o.durability = if a.sync == "normal" {
        Durability::Normal
    } else {
        Durability::Full
    };
    // Tick often enough to notice a silent robot well within its timeout.
    let wall_timeout = dead_timeout / o.settings.speedup;
    o.tick = Duration::from_secs_f64((wall_timeout / 8.0).clamp(0.02, 1.0));
    // Listen first: while the store's log replays, calls get `503 starting` instead of a
    // refused connection (baton_server::starting).
    let listener = tokio::net::TcpListener::bind(&a.addr)
        .await
        .with_context(|| format!("cannot listen on {}", a.addr))?;
    let addr = listener.local_addr()?;
    let base = format!("http://{addr}");
    let gate = StartGate::new();
    let (http_stop, http_stopped) = tokio::sync::oneshot::channel::<()>();
    let grace = net.shutdown_grace;
    let mut http = tokio::spawn(baton_server::net::serve(
        listener,
        gate.router(),
        net,
        async move {
            let _ = http_stopped.await;
        },
    ));
    eprintln!(
        "baton serve: opening the store {} (calls to {base} get 503 `starting` until it is ready)",
        o.db_path().display()
    );
    let opening = o.clone();
    let open = tokio::task::spawn_blocking(move || Server::open(opening));
    let server = tokio::select! {
        r = open => r
            .context("opening the store stopped")?
            .with_context(|| format!("cannot open the store in {}", a.data.display()))?,
        s = signals.first() => {
            // The replay writes nothing until it is done; the store is as it was.
            eprintln!("baton serve: {s} while the store was opening: stopped");
            return Ok(ExitCode::SUCCESS);
        }
    };
    let engine = server.engine.clone();
    let bridge = crate::vda::start(
        a.vda5050.as_deref(),
        a.vda5050_credentials.as_deref(),
        a.vda5050_ca.as_deref(),
        fleet_text.as_deref(),
        &engine,
    )
    .await?;
    let limiter = RateLimiter::new(rates, engine.creds.clone());
    let mut app = baton_server::api::app_with(engine.clone(), Arc::clone(&limiter));
    let bridge = bridge.map(|(handle, routes)| {
        app = routes.merge(app.clone());
        handle
    });
    gate.open(app);
    eprintln!("baton serve: listening on {base} (API at {base}/api/v1, OpenAPI at {base}/api/v1/openapi.json)");
    eprintln!(
        "  store {} — {} ops replayed in {:.2} s; clock ×{}",
        o.db_path().display(),
        server.replayed,
        server.replay_seconds,
        engine.clock.speedup()
    );
    if server.secrets.operator.is_none() {
        ignored_settings(&a, &engine);
    }
    if !server.revision_mismatches.is_empty() {
        eprintln!(
            "  warning: replayed plans differ from the stored revisions for {:?}",
            server.revision_mismatches
        );
    }
    let op_file = a.data.join(baton_server::OPERATOR_TOKEN_FILE);
    match &server.secrets.operator {
        Some(t) => eprintln!("  operator token: {t} (also in {})", op_file.display()),
        None => eprintln!("  operator token: in {}", op_file.display()),
    }
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let mut tasks = Vec::new();
    if a.demo {
        let key = demo_person(&server, &a.data, DEMO_PERSON).await?;
        eprintln!(
            "  demo person key: {key} (also in {})",
            a.data.join(DEMO_KEY_FILE).display()
        );
        eprintln!(
            "  try: curl -s -X POST {base}/api/v1/requests -H 'Authorization: Bearer {key}' \\\n         -H 'Content-Type: application/json' -d '{{\"pickup\":\"mailroom\",\"dropoff\":\"R204\",\"window\":\"soft\"}}'"
        );
        eprintln!("       curl -sN {base}/api/v1/events -H 'Authorization: Bearer {key}'");
        // The fleet file's VDA 5050 robots are the bridge's, not the simulated fleet's.
        let vda = crate::vda::vehicle_ids(fleet_text.as_deref());
        let mut robots = robot_tokens(&server, &a.data)?;
        robots.retain(|r| !vda.contains(&r.id));
        let fleet = FleetOptions {
            server: base.clone(),
            robots,
            faults: Vec::new(),
            heartbeat: None,
            report_hops: true,
        };
        let rx = stop_rx.clone();
        tasks.push(tokio::spawn(async move {
            if let Err(e) = run_fleet(fleet, rx).await {
                eprintln!("demo fleet: {e}");
            }
        }));
        if a.demo_every > 0.0 {
            // The demo's own traffic is another person's, so a person signed in with the demo
            // key sees only what they asked for, never buried under the demo's requests
            // (the operator sees both).
            let traffic = demo_person(&server, &a.data, DEMO_TRAFFIC).await?;
            tasks.push(tokio::spawn(demo_requests(
                base.clone(),
                traffic,
                a.demo_every / engine.clock.speedup(),
                stop_rx.clone(),
            )));
        }
        tasks.push(tokio::spawn(print_events(engine.clone(), stop_rx.clone())));
    }
    let signal = tokio::select! {
        s = signals.first() => s,
        r = &mut http => {
            // The server stopped by itself (it does not, short of a panic): stop the rest.
            engine.begin_shutdown();
            let _ = stop_tx.send(true);
            engine.stop();
            r.context("the HTTP server failed")??;
            bail!("the HTTP server stopped unexpectedly");
        }
    };
    eprintln!(
        "baton serve: {signal}: shutting down (clock stopped; open streams closed within {} s)",
        grace.as_secs_f64()
    );
    signals.exit_on_second();
    if let Some(b) = bridge {
        b.stop().await;
    }
    shut_down(Shutdown {
        engine: &engine,
        demo_stop: stop_tx,
        demo_tasks: tasks,
        http_stop,
        http,
        grace,
    })
    .await;
    if limiter.refused() > 0 {
        eprintln!(
            "baton serve: {} calls were refused by the rate limits",
            limiter.refused()
        );
    }
    eprintln!("baton serve: stopped");
    Ok(ExitCode::SUCCESS)
}

/// What a shutdown stops, in order.
struct Shutdown<'a> {
    engine: &'a baton_server::Engine,
    demo_stop: tokio::sync::watch::Sender<bool>,
    demo_tasks: Vec<tokio::task::JoinHandle<()>>,
    http_stop: tokio::sync::oneshot::Sender<()>,
    http: tokio::task::JoinHandle<std::io::Result<()>>,
    grace: Duration,
}

/// Longest the demo's robots and requests may take to stop.
const DEMO_STOP: Duration = Duration::from_millis(500);
/// Longest the engine may take to run the jobs queued before its stop (and commit them).
const ENGINE_STOP: Duration = Duration::from_millis(1000);

/// The graceful shutdown: (1) the engine's clock stops and event streams and long-polls are
/// told to end, so nobody is declared dead by the shutdown; (2) the demo fleet and demo
/// requests stop; (3) the HTTP server stops accepting and gives open connections `grace` to
/// finish, then drops them; (4) the engine runs what was queued, commits, and its thread ends.
/// Each step is bounded, so this returns within 0.5 + grace + 1 s (+ a margin) whatever the
/// clients do.
async fn shut_down(s: Shutdown<'_>) {
    s.engine.begin_shutdown();
    let _ = s.demo_stop.send(true);
    let mut demo = s.demo_tasks;
    let all = futures_join(&mut demo);
    if tokio::time::timeout(DEMO_STOP, all).await.is_err() {
        for t in &demo {
            t.abort();
        }
    }
    let _ = s.http_stop.send(());
    let mut http = s.http;
    match tokio::time::timeout(s.grace + Duration::from_millis(500), &mut http).await {
        Ok(Ok(Err(e))) => eprintln!("baton serve: the HTTP server: {e}"),
        Ok(_) => {}
        Err(_) => http.abort(),
    }
    s.engine.stop();
    if !engine_stopped(s.engine, ENGINE_STOP).await {
        eprintln!(
            "baton serve: the engine did not finish its queued work within {} s; exiting (what \
             was not committed was not acknowledged)",
            ENGINE_STOP.as_secs_f64()
        );
    }
}

/// Waits for every task in `tasks` (finished ones stay, so a timeout can abort the rest).
async fn futures_join(tasks: &mut [tokio::task::JoinHandle<()>]) {
    for t in tasks.iter_mut() {
        let _ = t.await;
    }
}

/// Waits (at most `limit`) until the engine thread has ended: a job queued after
/// [`baton_server::Engine::stop`] never runs, and its answer channel closes when the thread,
/// having run and committed everything queued before the stop, drops its queue.
async fn engine_stopped(engine: &baton_server::Engine, limit: Duration) -> bool {
    tokio::time::timeout(limit, engine.call(|_| ()))
        .await
        .is_ok_and(|r| r.is_err())
}

/// SIGINT and SIGTERM, listened to from start-up on.
struct Signals {
    #[cfg(unix)]
    int: tokio::signal::unix::Signal,
    #[cfg(unix)]
    term: tokio::signal::unix::Signal,
}

impl Signals {
    fn new() -> anyhow::Result<Signals> {
        #[cfg(unix)]
        {
            use tokio::signal::unix::{signal, SignalKind};
            Ok(Signals {
                int: signal(SignalKind::interrupt()).context("cannot listen for SIGINT")?,
                term: signal(SignalKind::terminate()).context("cannot listen for SIGTERM")?,
            })
        }
        #[cfg(not(unix))]
        Ok(Signals {})
    }

    /// The first signal's name.
    async fn first(&mut self) -> &'static str {
        #[cfg(unix)]
        {
            tokio::select! {
                _ = self.int.recv() => "SIGINT",
                _ = self.term.recv() => "SIGTERM",
            }
        }
        #[cfg(not(unix))]
        {
            let _ = tokio::signal::ctrl_c().await;
            "Ctrl-C"
        }
    }

    /// A second signal during the shutdown ends the process at once (status 130).
    fn exit_on_second(mut self) {
        tokio::spawn(async move {
            let s = self.first().await;
            eprintln!("baton serve: {s} again: exiting now");
            std::process::exit(130);
        });
    }
}

const DEMO_KEY_FILE: &str = "demo-person-key";

/// On a store that existed: says which of the settings given differ from those the store was
/// made with and keeps (so an operator who restarts with another `--speedup` knows it had no
/// effect). The map and fleet files are read only to make a new store.
fn ignored_settings(a: &ServeArgs, engine: &baton_server::Engine) {
    let stored = [
        ("--speedup", a.speedup, engine.clock.speedup()),
        (
            "--dead-timeout",
            a.dead_timeout,
            engine.planner.dead_timeout.0,
        ),
        (
            "--delay-threshold",
            a.delay_threshold,
            engine.planner.delay_threshold.0,
        ),
    ];
    for (flag, given, kept) in stored {
        if let Some(g) = given.filter(|g| (g - kept).abs() > 1e-9) {
            eprintln!(
                "  note: this store keeps the {flag} it was made with ({kept}); {g} is not used"
            );
        }
    }
    if let Some(given) = &a.max_waiting {
        let kept = engine.planner.max_waiting_per_robot;
        if max_waiting(given).ok() != Some(kept) {
            let kept = kept.map_or_else(|| "none".to_string(), |n| n.to_string());
            eprintln!("  note: this store keeps the --max-waiting it was made with ({kept}); {given} is not used");
        }
    }
    if a.map.is_some() || a.fleet.is_some() {
        eprintln!("  note: the store keeps the map and fleet it was made with; the files given are not used");
    }
}

/// `--max-waiting`: a whole number of requests per robot, at least 1, or `none`.
fn max_waiting(text: &str) -> anyhow::Result<Option<usize>> {
    if text == "none" {
        return Ok(None);
    }
    match text.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(Some(n)),
        _ => bail!("--max-waiting must be a whole number of requests per robot ≥ 1, or `none` (got {text:?})"),
    }
}

/// A person the demo makes: id, name, and the file in the data folder that keeps their key.
struct DemoPerson {
    id: &'static str,
    name: &'static str,
    file: &'static str,
}

/// The person whose key the demo prints, for the dashboard and curl.
const DEMO_PERSON: DemoPerson = DemoPerson {
    id: "demo",
    name: "demo person",
    file: DEMO_KEY_FILE,
};

/// The person the demo's random requests (`--demo-every`) are made as.
const DEMO_TRAFFIC: DemoPerson = DemoPerson {
    id: "demo-traffic",
    name: "the demo's other people",
    file: "demo-traffic-key",
};

/// A demo person's key: made once, kept in the data folder. The file is written (atomically)
/// before the key is stored, and a key in the file that the store does not know (a kill came
/// between the two) is stored now, so a kill at any moment leaves a key that works.
async fn demo_person(server: &Server, data: &Path, who: DemoPerson) -> anyhow::Result<String> {
    let file = data.join(who.file);
    let key = match std::fs::read_to_string(&file) {
        Ok(k) if !k.trim().is_empty() => k.trim().to_string(),
        _ => {
            let k = baton_server::auth::new_secret("pk_");
            baton_server::write_secret(&file, &format!("{k}\n"))?;
            k
        }
    };
    if server.engine.creds.lookup(&key).is_none() {
        let k = key.clone();
        server
            .engine
            .run(move |ctx| {
                ctx.person_if_absent(who.id, who.name)?;
                ctx.add_credential(&k, baton_server::auth::Caller::Person(who.id.into()))
            })
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    Ok(key)
}

/// Robot tokens: made with the store, kept in the data folder.
pub(crate) fn robot_tokens(server: &Server, data: &Path) -> anyhow::Result<Vec<SimRobot>> {
    if !server.secrets.robots.is_empty() {
        return Ok(server
            .secrets
            .robots
            .iter()
            .map(|(id, token)| SimRobot {
                id: id.clone(),
                token: token.clone(),
            })
            .collect());
    }
    crate::server_io::read_tokens(&data.join(baton_server::ROBOT_TOKENS_FILE), None)
}

/// Posts a request between two random rooms every `every` wall seconds.
async fn demo_requests(
    base: String,
    key: String,
    every: f64,
    mut stop: tokio::sync::watch::Receiver<bool>,
) {
    use rand::seq::SliceRandom;
    use rand::SeedableRng;
    let places = [
        "R101",
        "R102",
        "R103",
        "R104",
        "R201",
        "R202",
        "R203",
        "R204",
        "kitchen",
        "mailroom",
        "printer",
        "reception",
        "lab",
        "meeting",
    ];
    let client = reqwest::Client::new();
    let mut rng = rand::rngs::StdRng::from_entropy();
    loop {
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_secs_f64(every.max(0.05))) => {}
            _ = stop.changed() => return,
        }
        let mut two = places.choose_multiple(&mut rng, 2);
        let (Some(p), Some(d)) = (two.next(), two.next()) else {
            continue;
        };
        let body = NewRequest {
            pickup: (*p).to_string(),
            dropoff: (*d).to_string(),
            earliest: None,
            latest: None,
            window: Window::Soft,
            size: None,
        };
        let _ = client
            .post(format!("{base}/api/v1/requests"))
            .bearer_auth(&key)
            .json(&body)
            .send()
            .await;
    }
}

/// Prints committed events (demo), one line each.
async fn print_events(engine: baton_server::Engine, mut stop: tokio::sync::watch::Receiver<bool>) {
    let mut rx = engine.events.subscribe();
    loop {
        let e = tokio::select! {
            e = rx.recv() => e,
            _ = stop.changed() => return,
        };
        match e {
            Ok(e) if e.kind != "plan_revised" => {
                let who = [e.robot.as_deref(), e.to_robot.as_deref(), e.item.as_deref()]
                    .iter()
                    .flatten()
                    .copied()
                    .collect::<Vec<_>>()
                    .join(" ");
                let more = e.detail.map(|d| format!(" ({d})")).unwrap_or_default();
                eprintln!("  t={:>8.1}  {:<22} {who}{more}", e.time, e.kind);
            }
            Ok(_) => {}
            Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => {}
            Err(_) => return,
        }
    }
}
