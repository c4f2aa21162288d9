//! `baton serve`: the fleet server (HTTP API v1, SQLite store in a data folder). `--demo` adds
//! the built-in office floor, a simulated fleet driving against the same API in this process,
//! and a stream of demo requests, so deliveries start at once.

use crate::Outcome;
use anyhow::{bail, Context};
use baton::units::Time;
use baton_server::fleet::{run_fleet, FleetOptions, SimRobot};
use baton_server::wire::{NewRequest, Window};
use baton_server::{Durability, Options, Server};
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

/// `baton serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// The built-in office floor with four simulated robots and demo requests.
    #[arg(long)]
    pub demo: bool,
    /// Map file: a `baton-scenario/1` map object, or a whole scenario (its map and params).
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
    /// A robot this many server seconds late on its next action is delayed (new store).
    #[arg(long, default_value_t = 30.0)]
    pub delay_threshold: f64,
    /// A robot silent this many server seconds is dead (new store).
    #[arg(long, default_value_t = 60.0)]
    pub dead_timeout: f64,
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
}

fn read(path: &Path) -> anyhow::Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

/// Runs `baton serve`.
pub fn run(a: ServeArgs) -> Outcome {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    crate::serve::init_logging();
    rt.block_on(serve(a))
}

async fn serve(a: ServeArgs) -> Outcome {
    let scenario = match (&a.map, &a.fleet) {
        (Some(m), f) => {
            let fleet = match f {
                Some(f) => read(f)?,
                None => r#"{"robots": []}"#.to_string(),
            };
            baton_server::setup::scenario(&read(m)?, &fleet)?
        }
        (None, Some(f)) if a.demo => {
            baton_server::setup::scenario(baton_server::setup::OFFICE_MAP, &read(f)?)?
        }
        (None, None) if a.demo => baton_server::setup::demo_scenario(),
        _ => bail!("give --map FILE (and usually --fleet FILE), or --demo"),
    };
    for (v, name) in [
        (a.delay_threshold, "--delay-threshold"),
        (a.dead_timeout, "--dead-timeout"),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{name} must be a number of seconds > 0");
        }
    }
    let mut o = Options::new(&a.data, scenario);
    o.db = a.db.clone();
    o.settings.speedup = a.speedup.unwrap_or(if a.demo { 5.0 } else { 1.0 });
    if !(o.settings.speedup.is_finite() && o.settings.speedup > 0.0) {
        bail!("--speedup must be a number > 0");
    }
    o.settings.planner.delay_threshold = Time(a.delay_threshold);
    o.settings.planner.dead_timeout = Time(a.dead_timeout);
    o.settings.planner.auction.transfers = !a.no_transfers;
    o.settings.planner.transfer_scope = a.transfer_scope.into();
    o.durability = if a.sync == "normal" {
        Durability::Normal
    } else {
        Durability::Full
    };
    // Tick often enough to notice a silent robot well within its timeout.
    let wall_timeout = a.dead_timeout / o.settings.speedup;
    o.tick = Duration::from_secs_f64((wall_timeout / 8.0).clamp(0.02, 1.0));
    let server = Server::open(o.clone())
        .with_context(|| format!("cannot open the store in {}", a.data.display()))?;
    let engine = server.engine.clone();
    let listener = tokio::net::TcpListener::bind(&a.addr)
        .await
        .with_context(|| format!("cannot listen on {}", a.addr))?;
    let addr = listener.local_addr()?;
    let base = format!("http://{addr}");
    eprintln!("baton serve: listening on {base} (API at {base}/api/v1, OpenAPI at {base}/api/v1/openapi.json)");
    eprintln!(
        "  store {} — {} ops replayed in {:.2} s; clock ×{}",
        o.db_path().display(),
        server.replayed,
        server.replay_seconds,
        engine.clock.speedup()
    );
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
        let key = demo_person(&server, &a.data).await?;
        eprintln!(
            "  demo person key: {key} (also in {})",
            a.data.join(DEMO_KEY_FILE).display()
        );
        eprintln!(
            "  try: curl -s -X POST {base}/api/v1/requests -H 'Authorization: Bearer {key}' \\\n         -H 'Content-Type: application/json' -d '{{\"pickup\":\"mailroom\",\"dropoff\":\"R204\",\"window\":\"soft\"}}'"
        );
        eprintln!("       curl -sN {base}/api/v1/events -H 'Authorization: Bearer {key}'");
        let robots = robot_tokens(&server, &a.data)?;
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
            tasks.push(tokio::spawn(demo_requests(
                base.clone(),
                key,
                a.demo_every / engine.clock.speedup(),
                stop_rx.clone(),
            )));
        }
        tasks.push(tokio::spawn(print_events(engine.clone(), stop_rx.clone())));
    }
    let app = baton_server::app(engine.clone());
    let shutdown = async move {
        let _ = tokio::signal::ctrl_c().await;
        eprintln!("baton serve: shutting down");
        let _ = stop_tx.send(true);
    };
    baton_server::run(listener, app, shutdown).await?;
    for t in tasks {
        let _ = t.await;
    }
    engine.stop();
    Ok(ExitCode::SUCCESS)
}

/// Warnings and errors to stderr (`RUST_LOG` chooses more, e.g. `RUST_LOG=info`). Secrets are
/// never logged: requests are traced by method and path only.
pub(crate) fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

const DEMO_KEY_FILE: &str = "demo-person-key";

/// The demo person's key: made once, kept in the data folder.
async fn demo_person(server: &Server, data: &Path) -> anyhow::Result<String> {
    let file = data.join(DEMO_KEY_FILE);
    if let Ok(k) = std::fs::read_to_string(&file) {
        return Ok(k.trim().to_string());
    }
    let key = server
        .engine
        .run(|ctx| {
            ctx.new_person("demo", "demo person")?;
            ctx.new_credential("pk_", baton_server::auth::Caller::Person("demo".into()))
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    baton_server::write_secret(&file, &format!("{key}\n"))?;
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
    crate::fleet_sim::read_tokens(&data.join(baton_server::ROBOT_TOKENS_FILE), None)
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
