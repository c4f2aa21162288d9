//! Baton's fleet server: the online planner behind an HTTP API, with an embedded SQLite store,
//! a robot protocol, failure detection and access control. Its HTTP clients (simulated fleets,
//! the load benchmark) are in the `baton-fleet` crate.
//!
//! People post pickup-and-delivery requests and are answered at once (accepted with the robots
//! and planned times, or rejected with the reason). Robots report where they are and what they
//! have begun (that is also their heartbeat) and read their plans, long-polling for revisions.
//! The server advances the planner on every report and on a periodic tick, so late robots are
//! handled as delayed and silent ones as dead. Every change is committed to the store before it
//! is acknowledged; a restart replays the stored input log and carries on.
//!
//! # Layout
//! - [`api`]: the router ([`api::app`]), its OpenAPI document, and the handlers (people,
//!   robots, operators, everyone). [`dashboard`]: the web page served at `/`.
//! - [`engine`]: the one thread that owns the state and the store; group commit.
//! - [`core`]: the deterministic state machine around [`baton::online::Planner`]: ops in,
//!   views out; `core::check` validates, `core::views` renders.
//! - [`ops`]: the input log's entries. [`store`]: SQLite, migrations. [`history`]: the executed
//!   history as `baton-plan/1`.
//! - [`auth`]: tokens, hashing, roles. [`error`]: the one HTTP error type. [`wire`]: API types.
//! - [`clock`]: server time; [`humane`]: times and durations in words. [`ids`]: the id
//!   grammar. [`setup`]: map and fleet files, the demo office.
//! - [`net`]: the accept loop with timeouts, a connection cap and a bounded graceful shutdown;
//!   [`ratelimit`]: per-credential rate limits (429).
//!
//! # Example
//! ```no_run
//! # async fn demo() -> Result<(), Box<dyn std::error::Error>> {
//! let dir = tempfile::tempdir()?;
//! let server = baton_server::Server::open(baton_server::Options::demo(dir.path()))?;
//! let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
//! let addr = listener.local_addr()?;
//! let app = baton_server::app(server.engine.clone());
//! tokio::spawn(baton_server::run(listener, app, std::future::pending()));
//! println!("serving on http://{addr}, operator token {:?}", server.secrets.operator);
//! # Ok(()) }
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod api;
pub mod auth;
pub mod clock;
pub mod core;
pub mod dashboard;
pub mod engine;
pub mod error;
pub mod history;
pub mod humane;
pub mod ids;
pub mod net;
pub mod ops;
pub mod ratelimit;
pub mod setup;
pub mod starting;
pub mod store;
pub mod wire;

pub use api::app;
pub use engine::{Engine, StoreSettings};
pub use net::NetLimits;
pub use ratelimit::RateLimits;
pub use store::Durability;

use baton::model::Scenario;
use baton::online::PlannerConfig;
use baton::units::Time;
use std::future::Future;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How to open a server.
#[derive(Clone, Debug)]
pub struct Options {
    /// Data folder: the store and the secrets files live here.
    pub data_dir: PathBuf,
    /// The store file (default `<data_dir>/baton.db`).
    pub db: Option<PathBuf>,
    /// Map, parameters and first fleet, for a new store (an existing store keeps its own).
    pub scenario: Scenario,
    /// Thresholds and clock speed-up, for a new store.
    pub settings: StoreSettings,
    /// Commit durability.
    pub durability: Durability,
    /// Wall time between planner ticks.
    pub tick: Duration,
    /// A manual clock (tests).
    pub manual_clock: bool,
}

/// Transfer bids a request, report or re-plan may look at before it places its items by
/// insertion alone (`PlannerConfig::transfer_budget`). An ordinary request of the paper's
/// experiment looks at a few hundred to a few thousand; the bound keeps a re-plan in a fleet
/// whose plans are tied together by many hand-overs from holding up the server for seconds.
/// Measured with the load benchmark (docs/server.md): unbounded, single operations took up to
/// 33 s and the run never finished its window; at 2,000, 3.9 requests/s; at 300, 19.3.
pub const DEFAULT_TRANSFER_BUDGET: u64 = 300;

/// Transfer-search work a request, report or re-plan may look at
/// (`PlannerConfig::transfer_work_budget`; a bid weighs its holder's legs in the item's
/// portion times the square of the joining robot's plan length). The bid count above does not
/// see how long plans are: with four robots holding 25 items each, 300 bids held the engine up
/// for 1–10 s a request and robots' reports waited behind them. 60,000 is about 300 bids of the
/// paper's grid at 80 robots (3 legs against 8-action plans); there it binds on few requests
/// (the load benchmark planned 952 hand-over halves in 30 s against 1,017 without it), while a
/// bid over 50-action plans weighs some 7,500.
pub const DEFAULT_TRANSFER_WORK_BUDGET: u64 = 60_000;

/// Admission limit of a new store (`PlannerConfig::max_waiting_per_robot`): a request is
/// rejected at once ("the fleet is saturated") while this many accepted requests per working
/// robot wait for their pickup. Without it, clients that post faster than the robots deliver
/// grow the backlog without end, and the paper's rule for a delayed robot (re-auction every
/// item it has not picked up) then re-inserts hundreds of items into plans hundreds of actions
/// long: on the office floor with four robots and four clients posting back to back, the engine
/// was held for minutes by one delay after some 1,900 requests. 25 is hours of work for an
/// office robot and above anything the load benchmark (3 live items per robot) comes near.
pub const DEFAULT_MAX_WAITING: usize = 25;

/// Most robots a group of plans tied together by planned hand-overs may hold
/// (`PlannerConfig::max_tied`): 2, so a transfer bid ties a robot to at most one partner at a
/// time and does not plan a chain of hand-overs (joint and chain bids for an item no single
/// robot, or no pair, may carry are not bounded: they decide whether a request is accepted at
/// all). Each bid walks the tied group downstream of its change;
/// in the load benchmark (docs/server.md) unbounded groups grew to 20–40 of the 80 robots and
/// a request took 24 ms to plan on average, against 2.2 ms at this bound.
pub const DEFAULT_MAX_TIED: usize = 2;

/// Longest a robot may be planned to stand at a meeting point for its partner, in server
/// seconds (`PlannerConfig::max_handover_wait`). A schedule's cost does not price idle robots,
/// and without a bound a busy fleet planned hand-overs that kept robots waiting for minutes
/// while requests queued for them.
pub const DEFAULT_MAX_HANDOVER_WAIT: f64 = 60.0;

impl Options {
    /// Options for `scenario` in `data_dir` with default thresholds (delayed 30 s late, dead
    /// after 60 s silent) at real time.
    pub fn new(data_dir: &Path, scenario: Scenario) -> Options {
        Options {
            data_dir: data_dir.to_path_buf(),
            db: None,
            scenario,
            settings: StoreSettings {
                planner: PlannerConfig {
                    delay_threshold: Time(30.0),
                    dead_timeout: Time(60.0),
                    // Bounded work per request at large live sets (see `TransferScope`).
                    transfer_scope: baton::auction::TransferScope::Touched,
                    transfer_budget: Some(DEFAULT_TRANSFER_BUDGET),
                    transfer_work_budget: Some(DEFAULT_TRANSFER_WORK_BUDGET),
                    max_tied: Some(DEFAULT_MAX_TIED),
                    max_handover_wait: Some(Time(DEFAULT_MAX_HANDOVER_WAIT)),
                    max_waiting_per_robot: Some(DEFAULT_MAX_WAITING),
                    ..PlannerConfig::default()
                },
                speedup: 1.0,
            },
            durability: Durability::Full,
            tick: Duration::from_millis(500),
            manual_clock: false,
        }
    }
    /// The demo: the office floor and its robots, five times real time.
    pub fn demo(data_dir: &Path) -> Options {
        let mut o = Options::new(data_dir, setup::demo_scenario());
        o.settings.speedup = 5.0;
        o
    }
    /// The store path.
    pub fn db_path(&self) -> PathBuf {
        self.db
            .clone()
            .unwrap_or_else(|| self.data_dir.join("baton.db"))
    }
}

/// Secrets made when the store was created (they are stored hashed only; these are also written
/// to files in the data folder, readable by the owner only).
#[derive(Clone, Debug, Default)]
pub struct Secrets {
    /// The operator token.
    pub operator: Option<String>,
    /// Robot id → token, for the robots the store was created with.
    pub robots: Vec<(String, String)>,
}

/// An open server: the engine and what opening it found.
#[derive(Debug)]
pub struct Server {
    /// The engine (clone it into [`app`]).
    pub engine: Engine,
    /// Secrets made now (empty when the store existed).
    pub secrets: Secrets,
    /// Ops replayed from the store.
    pub replayed: u64,
    /// Seconds the replay took.
    pub replay_seconds: f64,
    /// Robots whose replayed plan revision differs from the stored one (should be empty).
    pub revision_mismatches: Vec<String>,
}

/// Name of the operator token file in the data folder.
pub const OPERATOR_TOKEN_FILE: &str = "operator-token";
/// Name of the robot tokens file (`{"robot id": "token"}`) in the data folder.
pub const ROBOT_TOKENS_FILE: &str = "robot-tokens.json";

/// Writes a secret file readable by the owner only, atomically: the text goes to a temporary
/// file in the same folder, is synced to disk, and is then renamed over `path` (and the
/// folder synced), so a kill at any moment leaves the old file or the new one, never a part.
///
/// # Errors
/// I/O errors.
pub fn write_secret(path: &Path, text: &str) -> std::io::Result<()> {
    use std::io::Write;
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("secret");
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let mut o = std::fs::OpenOptions::new();
    o.write(true).create(true).truncate(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.mode(0o600);
    }
    let mut f = o.open(&tmp)?;
    f.write_all(text.as_bytes())?;
    f.sync_all()?;
    drop(f);
    std::fs::rename(&tmp, path)?;
    // The rename is durable once the folder is.
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Writes the secrets of a new store into the data folder (see [`Server::open`]).
fn keep_secrets(data_dir: &Path, secrets: &Secrets) -> std::io::Result<()> {
    let map: serde_json::Map<String, serde_json::Value> = secrets
        .robots
        .iter()
        .map(|(id, t)| (id.clone(), serde_json::Value::String(t.clone())))
        .collect();
    let text = serde_json::to_string_pretty(&map).unwrap_or_default();
    write_secret(&data_dir.join(ROBOT_TOKENS_FILE), &text)?;
    if let Some(t) = &secrets.operator {
        write_secret(&data_dir.join(OPERATOR_TOKEN_FILE), &format!("{t}\n"))?;
    }
    Ok(())
}

/// Makes the data folder (owner-only on Unix) if it does not exist.
fn make_data_dir(dir: &Path) -> std::io::Result<()> {
    if dir.is_dir() {
        return Ok(());
    }
    let mut b = std::fs::DirBuilder::new();
    b.recursive(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::DirBuilderExt;
        b.mode(0o700);
    }
    b.create(dir)
}

/// Errors opening a server.
#[derive(Debug, thiserror::Error)]
pub enum ServerError {
    /// The engine or store.
    #[error(transparent)]
    Open(#[from] engine::OpenError),
    /// The data folder.
    #[error("data folder: {0}")]
    Io(#[from] std::io::Error),
}

impl Server {
    /// Opens (or creates) the store and starts the engine. A new store gets an operator token
    /// and robot tokens, written to the data folder.
    ///
    /// # Errors
    /// The data folder or the store could not be used.
    pub fn open(o: Options) -> Result<Server, ServerError> {
        make_data_dir(&o.data_dir)?;
        // A new store's secrets are written before the store's creation commits: a kill at any
        // moment of a first start leaves no store (the next start makes everything anew) or a
        // store whose secrets are in the folder.
        let data_dir = o.data_dir.clone();
        let opened = Engine::open_with(
            &o.db_path(),
            o.durability,
            &o.scenario,
            &o.settings,
            o.manual_clock,
            o.tick,
            &mut |s| keep_secrets(&data_dir, s),
        )?;
        let secrets = Secrets {
            operator: opened.new_operator_token,
            robots: opened.new_robot_tokens,
        };
        Ok(Server {
            engine: opened.engine,
            secrets,
            replayed: opened.replayed,
            replay_seconds: opened.replay_seconds,
            revision_mismatches: opened.revision_mismatches,
        })
    }
}

/// Serves `app` on `listener` until `shutdown` resolves, with the default [`NetLimits`]
/// (timeouts, connection cap, a graceful shutdown of at most 3 s): see [`net::serve`].
///
/// # Errors
/// I/O errors of the listener.
pub async fn run(
    listener: tokio::net::TcpListener,
    app: axum::Router,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    net::serve(listener, app, NetLimits::default(), shutdown).await
}
