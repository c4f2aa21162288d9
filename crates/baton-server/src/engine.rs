//! The engine: one thread owns the [`Core`] and the [`Store`] and runs every job in order.
//!
//! Handlers send jobs (closures over a [`Ctx`]); the engine takes whatever jobs are queued (up to
//! [`MAX_BATCH`]), runs them one after another inside one SQLite transaction, commits, and only
//! then releases their answers, events, credentials and plan revisions. So nothing a client is
//! told can be lost by a crash (group commit: one disk sync serves a whole batch), and reads see
//! only committed state. If a commit fails, every answer of the batch becomes a 503 and the core
//! is rebuilt from the store, undoing the batch in memory too.
//!
//! Between jobs the engine ticks the planner (`Op::Tick`) every `tick` of wall time, so robots
//! that fall silent are declared dead even when nobody calls.
//!
//! A job runs at the server time it was sent to the engine ([`Ctx::now`]), not at the time the
//! engine got to it: the planner sees every input at the time it arrived, in the order it
//! arrived. So a report held up behind slow planning is judged as of when the robot sent it (not
//! refused as late), and no op judges the silence of a robot whose report is waiting behind it.
//! A tick runs at the batch's time, and only when no job sent before that time is still queued
//! ([`Worker::may_tick`]).

use crate::auth::{hash_secret, new_secret, Caller, Credentials};
use crate::clock::Clock;
use crate::core::{Applied, Core, ReportRules};
use crate::error::ApiError;
use crate::ops::Op;
use crate::store::{AnswerRow, Batch, CredentialRow, Store, StoreError};
use crate::wire::EventView;
use baton::model::Scenario;
use baton::online::PlannerConfig;
use std::collections::HashMap;
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::{broadcast, oneshot, watch};

/// Most jobs run in one transaction.
pub const MAX_BATCH: usize = 256;

/// Engine time after which a batch stops taking jobs and commits: every answer of a batch waits
/// for its commit, so a burst of requests that each plan for a few milliseconds is answered in
/// slices of about this much instead of all at the end of the burst. Jobs left over run first in
/// the next batch, in order.
pub const BATCH_SLICE: Duration = Duration::from_millis(4);

type Job = Box<dyn FnOnce(&mut Ctx<'_>) + Send>;
type Deferred = Box<dyn FnOnce(bool) + Send>;

enum Msg {
    /// A job, with the server time at which it was sent.
    Run(Job, f64),
    /// Stop the clock: no more ticks (so nobody is declared dead or delayed while the server
    /// shuts down); jobs still run.
    Pause,
    Stop,
}

/// Engine-side time of one kind of op (planning only: the commit is counted apart).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OpTime {
    /// Ops of this kind applied.
    pub count: u64,
    /// Seconds spent applying them.
    pub seconds: f64,
    /// The longest one, in seconds.
    pub max: f64,
}

/// Where the engine thread's time went since it started: each kind of op, and the commits.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EngineTimes {
    /// By op kind (`request`, `report`, `tick`, …), in name order.
    pub ops: std::collections::BTreeMap<&'static str, OpTime>,
    /// Transaction commits (one per batch).
    pub commits: OpTime,
    /// Whole batches: their jobs (ops, plan revisions written, answers built), the commit and
    /// what follows it.
    pub batches: OpTime,
}

impl OpTime {
    fn add(&mut self, secs: f64) {
        self.count += 1;
        self.seconds += secs;
        self.max = self.max.max(secs);
    }
}

/// What a job sees: the core, the open transaction and the time.
pub struct Ctx<'a> {
    /// The state.
    pub core: &'a mut Core,
    batch: &'a Batch<'a>,
    answers: &'a mut HashMap<(String, String), AnswerRow>,
    now: f64,
    deferred: Vec<Deferred>,
    creds: Vec<(String, Caller)>,
    events: Vec<EventView>,
    failed: Option<String>,
    times: &'a Mutex<EngineTimes>,
}

impl Ctx<'_> {
    /// Server time of the job being run: when it was sent to the engine (or the batch's time,
    /// for a tick), never before the last op applied.
    pub fn now(&self) -> f64 {
        self.now.max(self.core.last_time())
    }

    fn store_err(&mut self, e: StoreError) -> ApiError {
        let msg = e.to_string();
        self.failed = Some(msg.clone());
        ApiError::store(msg)
    }

    /// Applies an op and logs it (with the plan revisions it caused) in this transaction.
    ///
    /// # Errors
    /// The op was refused (nothing changed), or the store failed.
    pub fn apply(&mut self, op: Op) -> Result<Applied, ApiError> {
        let t = self.now();
        let started = Instant::now();
        let applied = self.core.apply(t, &op)?;
        let took = started.elapsed().as_secs_f64();
        if let Ok(mut t) = self.times.lock() {
            t.ops.entry(op_kind(&op)).or_default().add(took);
        }
        if took > 0.1 {
            tracing::warn!(
                "slow op: {} took {:.0} ms ({} events)",
                op_kind(&op),
                took * 1000.0,
                applied.events.len()
            );
        }
        if applied.changed {
            let t = self.core.last_time();
            if let Err(e) = self.batch.log(t, &op) {
                return Err(self.store_err(e));
            }
            for &(r, rev) in &applied.revisions {
                let plan = serde_json::to_string(&self.core.plan_view(r, t)).unwrap_or_default();
                let id = self.core.robot_id(r).to_string();
                if let Err(e) = self.batch.plan_revision(&id, rev, t, &plan) {
                    return Err(self.store_err(e));
                }
            }
            self.events.extend(applied.events.iter().cloned());
        }
        Ok(applied)
    }

    /// The stored answer to a request made with this idempotency key.
    pub fn answer(&self, person: &str, key: &str) -> Option<&AnswerRow> {
        self.answers.get(&(person.to_string(), key.to_string()))
    }

    /// Stores the answer to a request made with an idempotency key.
    ///
    /// # Errors
    /// The store failed.
    pub fn keep_answer(&mut self, row: AnswerRow, item: &str) -> Result<(), ApiError> {
        if let Err(e) = self.batch.answer(&row, item) {
            return Err(self.store_err(e));
        }
        self.answers
            .insert((row.person.clone(), row.key.clone()), row);
        Ok(())
    }

    /// Makes a new secret for `caller`, stores its hash, and returns the secret. It works only
    /// once the batch commits.
    ///
    /// # Errors
    /// The store failed.
    pub fn new_credential(&mut self, prefix: &str, caller: Caller) -> Result<String, ApiError> {
        let secret = new_secret(prefix);
        self.add_credential(&secret, caller)?;
        Ok(secret)
    }

    /// Stores the hash of a secret made elsewhere (and already kept by its owner) for `caller`.
    /// It works only once the batch commits.
    ///
    /// # Errors
    /// The store failed.
    pub fn add_credential(&mut self, secret: &str, caller: Caller) -> Result<(), ApiError> {
        let row = CredentialRow {
            hash: hash_secret(secret),
            role: caller.role().to_string(),
            subject: caller.subject().to_string(),
        };
        let t = self.now();
        if let Err(e) = self.batch.credential(&row, t) {
            return Err(self.store_err(e));
        }
        self.creds.push((row.hash, caller));
        Ok(())
    }

    /// Stores a person.
    ///
    /// # Errors
    /// The store failed.
    pub fn new_person(&mut self, id: &str, name: &str) -> Result<(), ApiError> {
        let t = self.now();
        if let Err(e) = self.batch.person(id, name, t) {
            return Err(self.store_err(e));
        }
        Ok(())
    }

    /// Stores a person unless one with this id exists.
    ///
    /// # Errors
    /// The store failed.
    pub fn person_if_absent(&mut self, id: &str, name: &str) -> Result<(), ApiError> {
        let t = self.now();
        if let Err(e) = self.batch.person_if_absent(id, name, t) {
            return Err(self.store_err(e));
        }
        Ok(())
    }

    fn defer(&mut self, f: Deferred) {
        self.deferred.push(f);
    }
}

fn op_kind(op: &Op) -> &'static str {
    match op {
        Op::Request { .. } => "request",
        Op::Cancel { .. } => "cancel",
        Op::Report { .. } => "report",
        Op::Tick => "tick",
        Op::Resume => "resume",
        Op::Register { .. } => "register",
        Op::Decommission { .. } => "decommission",
        Op::Recommission { .. } => "recommission",
        Op::Dead { .. } => "dead",
        Op::Block { .. } => "block",
        Op::Reopen { .. } => "reopen",
        Op::CloseDoor { .. } => "close_door",
        Op::OpenDoor { .. } => "open_door",
        Op::Unreachable { .. } => "unreachable",
        Op::Reachable { .. } => "reachable",
        Op::Observe { .. } => "observe",
        Op::Pause { .. } => "pause",
        Op::Unpause { .. } => "unpause",
    }
}

/// Settings fixed when a store is created.
#[derive(Clone, Debug)]
pub struct StoreSettings {
    /// Planner thresholds.
    pub planner: PlannerConfig,
    /// Speed-up of the clock.
    pub speedup: f64,
}

/// The handle handlers use to reach the engine.
#[derive(Clone)]
pub struct Engine {
    tx: mpsc::Sender<Msg>,
    /// Every robot's plan revision, after each commit.
    pub revisions: watch::Receiver<Arc<Vec<u64>>>,
    /// Committed events.
    pub events: broadcast::Sender<EventView>,
    /// Credentials in force.
    pub creds: Credentials,
    /// The clock.
    pub clock: Clock,
    /// Planner thresholds (fixed per store).
    pub planner: PlannerConfig,
    times: Arc<Mutex<EngineTimes>>,
    closing: Arc<watch::Sender<bool>>,
}

impl Engine {
    /// Begins a graceful shutdown: the clock stops first (the engine ticks no more, so no robot
    /// is declared dead or delayed by the shutdown itself), then every event stream and
    /// long-poll is told to end ([`Engine::closing`]). Requests and reports are still served
    /// until [`Engine::stop`].
    pub fn begin_shutdown(&self) {
        let _ = self.tx.send(Msg::Pause);
        self.closing.send_replace(true);
    }

    /// Becomes `true` when a shutdown has begun: long-lived responses (event streams,
    /// long-polls) end when it does.
    pub fn closing(&self) -> watch::Receiver<bool> {
        self.closing.subscribe()
    }

    /// Where the engine thread's time went so far (for benchmarks and diagnostics).
    pub fn times(&self) -> EngineTimes {
        self.times.lock().map(|t| t.clone()).unwrap_or_default()
    }
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine").finish_non_exhaustive()
    }
}

/// What opening the engine found or made.
#[derive(Debug)]
pub struct Opened {
    /// The handle.
    pub engine: Engine,
    /// The operator token, when the store was just created (it is never stored in clear).
    pub new_operator_token: Option<String>,
    /// Tokens of the robots the store was created with (robot id, token), when just created.
    pub new_robot_tokens: Vec<(String, String)>,
    /// Ops replayed from the log.
    pub replayed: u64,
    /// Seconds the replay took.
    pub replay_seconds: f64,
    /// Robots whose replayed revision differs from the stored one (should be empty).
    pub revision_mismatches: Vec<String>,
}

/// Errors opening the engine.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The stored scenario could not be read.
    #[error("the stored scenario is invalid: {0}")]
    Scenario(String),
    /// The secrets of a new store could not be written (the store was not created).
    #[error("cannot write the new store's secrets: {0}")]
    Secrets(std::io::Error),
}

struct Worker {
    core: Core,
    store: Store,
    answers: HashMap<(String, String), AnswerRow>,
    clock: Clock,
    creds: Credentials,
    rev_tx: watch::Sender<Arc<Vec<u64>>>,
    events: broadcast::Sender<EventView>,
    tick: Duration,
    /// For rebuilding after a failed commit.
    scenario: Scenario,
    planner: PlannerConfig,
    checkpoint_stop: Arc<std::sync::atomic::AtomicBool>,
    times: Arc<Mutex<EngineTimes>>,
    /// Server time at which a shutdown stopped the clock ([`Engine::begin_shutdown`]).
    frozen: Option<f64>,
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.checkpoint_stop
            .store(true, std::sync::atomic::Ordering::Relaxed);
    }
}

/// A planner bound as stored in `meta`: its value, or `none` for no bound.
fn bound_text<T: ToString>(bound: Option<T>) -> String {
    bound.map_or_else(|| "none".to_string(), |v| v.to_string())
}

/// A planner bound read back from `meta` (see [`bound_text`]): `None` when unbounded, and for
/// stores made before the setting existed.
fn meta_bound<T: std::str::FromStr>(store: &Store, key: &str) -> Result<Option<T>, StoreError> {
    Ok(match store.meta(key)?.as_deref() {
        None | Some("none") => None,
        Some(v) => v.parse().ok(),
    })
}

fn meta_f64(store: &Store, key: &str) -> Result<Option<f64>, StoreError> {
    Ok(store.meta(key)?.and_then(|v| v.parse().ok()))
}

/// A rebuilt core, the ops replayed, and the stored latest revision of each robot.
type Rebuilt = (Core, u64, Vec<(String, u64)>);

/// How reports are judged on a server whose clock runs `speedup` times real time: the clock
/// tolerance is two wall-clock seconds (network and scheduling jitter), in server seconds.
pub fn report_rules(speedup: f64) -> ReportRules {
    ReportRules {
        clock_tolerance: 2.0 * speedup.max(1.0),
        ..ReportRules::default()
    }
}

fn rebuild(
    store: &Store,
    sc: &Scenario,
    cfg: PlannerConfig,
    clock: &Clock,
) -> Result<Rebuilt, StoreError> {
    let mut core = Core::new(sc.clone(), cfg);
    core.set_report_rules(report_rules(clock.speedup()));
    core.set_clock(clock.epoch_unix(), clock.speedup());
    core.set_replaying(true);
    let mut n = 0;
    for (t, op) in store.ops()? {
        match core.apply(t, &op) {
            Ok(_) => n += 1,
            Err(e) => tracing::warn!("replay: op at t={t} refused: {e}"),
        }
    }
    core.set_replaying(false);
    let stored = store.latest_revisions()?;
    Ok((core, n, stored))
}

/// Logs and applies [`Op::Resume`] at the clock's time now: the server can hear robots again,
/// and the time it was down (or starting) counts against nobody.
fn resume(core: &mut Core, store: &mut Store, clock: &Clock) -> Result<(), StoreError> {
    let b = store.begin()?;
    match core.apply(clock.now(), &Op::Resume) {
        Ok(_) => b.log(core.last_time(), &Op::Resume)?,
        Err(e) => tracing::warn!("resume refused: {e}"),
    }
    b.commit()
}

impl Engine {
    /// Opens the store at `db` (creating it with `scenario` and `settings` when it is new) and
    /// starts the engine thread. An existing store keeps its own scenario and settings.
    ///
    /// # Errors
    /// The store could not be opened or its contents read.
    pub fn open(
        db: &std::path::Path,
        durability: crate::store::Durability,
        scenario: &Scenario,
        settings: &StoreSettings,
        manual_clock: bool,
        tick: Duration,
    ) -> Result<Opened, OpenError> {
        Engine::open_with(
            db,
            durability,
            scenario,
            settings,
            manual_clock,
            tick,
            &mut |_| Ok(()),
        )
    }

    /// [`Engine::open`], with `keep_secrets` called with the secrets of a store being created
    /// before its creation commits: a new store is there only once its secrets were kept (so
    /// a kill at any moment leaves no store, or a store whose secrets were kept), and a store
    /// whose `keep_secrets` failed is not created.
    ///
    /// # Errors
    /// The store could not be opened or its contents read, or `keep_secrets` failed.
    #[allow(clippy::too_many_arguments)]
    pub fn open_with(
        db: &std::path::Path,
        durability: crate::store::Durability,
        scenario: &Scenario,
        settings: &StoreSettings,
        manual_clock: bool,
        tick: Duration,
        keep_secrets: &mut dyn FnMut(&crate::Secrets) -> std::io::Result<()>,
    ) -> Result<Opened, OpenError> {
        let mut store = Store::open_exclusive(db, durability)?;
        let checkpoint_stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
        Store::checkpointer(db, Duration::from_secs(1), Arc::clone(&checkpoint_stop));
        let mut new_operator_token = None;
        let mut new_robot_tokens = Vec::new();
        if store.meta("scenario")?.is_none() {
            let token = new_secret("op_");
            let b = store.begin()?;
            for r in &scenario.robots {
                let t = new_secret("rt_");
                b.credential(
                    &CredentialRow {
                        hash: hash_secret(&t),
                        role: "robot".into(),
                        subject: r.id.clone(),
                    },
                    0.0,
                )?;
                new_robot_tokens.push((r.id.clone(), t));
            }
            b.set_meta("scenario", &baton::format::write_scenario(scenario))?;
            b.set_meta("epoch_unix", &crate::clock::unix_now().to_string())?;
            b.set_meta("speedup", &settings.speedup.to_string())?;
            b.set_meta(
                "delay_threshold",
                &settings.planner.delay_threshold.0.to_string(),
            )?;
            b.set_meta("dead_timeout", &settings.planner.dead_timeout.0.to_string())?;
            b.set_meta("transfers", &settings.planner.auction.transfers.to_string())?;
            b.set_meta(
                "transfer_scope",
                match settings.planner.transfer_scope {
                    baton::auction::TransferScope::All => "all",
                    baton::auction::TransferScope::Touched => "touched",
                },
            )?;
            let p = &settings.planner;
            b.set_meta("transfer_budget", &bound_text(p.transfer_budget))?;
            b.set_meta("transfer_work_budget", &bound_text(p.transfer_work_budget))?;
            b.set_meta(
                "max_handover_wait",
                &bound_text(p.max_handover_wait.map(|t| t.0)),
            )?;
            b.set_meta("max_tied", &bound_text(p.max_tied))?;
            b.set_meta(
                "max_waiting_per_robot",
                &bound_text(p.max_waiting_per_robot),
            )?;
            b.credential(
                &CredentialRow {
                    hash: hash_secret(&token),
                    role: "operator".into(),
                    subject: String::new(),
                },
                0.0,
            )?;
            keep_secrets(&crate::Secrets {
                operator: Some(token.clone()),
                robots: new_robot_tokens.clone(),
            })
            .map_err(OpenError::Secrets)?;
            b.commit()?;
            new_operator_token = Some(token);
        }
        let text = store.meta("scenario")?.unwrap_or_default();
        let sc =
            baton::format::read_scenario(&text).map_err(|e| OpenError::Scenario(e.to_string()))?;
        let mut planner = settings.planner;
        if let Some(v) = meta_f64(&store, "delay_threshold")? {
            planner.delay_threshold = baton::units::Time(v);
        }
        if let Some(v) = meta_f64(&store, "dead_timeout")? {
            planner.dead_timeout = baton::units::Time(v);
        }
        if let Some(v) = store.meta("transfers")? {
            planner.auction.transfers = v == "true";
        }
        // Stores from before the setting planned with every item in scope.
        planner.transfer_scope = match store.meta("transfer_scope")?.as_deref() {
            Some("touched") => baton::auction::TransferScope::Touched,
            _ => baton::auction::TransferScope::All,
        };
        // The bounds a store was made with (stores from before a bound existed had none), so
        // a replay re-plans exactly as the live server did.
        planner.transfer_budget = meta_bound(&store, "transfer_budget")?;
        planner.transfer_work_budget = meta_bound(&store, "transfer_work_budget")?;
        planner.max_tied = meta_bound(&store, "max_tied")?;
        planner.max_waiting_per_robot = meta_bound(&store, "max_waiting_per_robot")?;
        planner.max_handover_wait =
            meta_bound::<f64>(&store, "max_handover_wait")?.map(baton::units::Time);
        let clock = if manual_clock {
            Clock::manual()
        } else {
            let epoch = meta_f64(&store, "epoch_unix")?.unwrap_or_else(crate::clock::unix_now);
            let speedup = meta_f64(&store, "speedup")?.unwrap_or(settings.speedup);
            Clock::wall(epoch, speedup)
        };
        let t0 = Instant::now();
        let (mut core, replayed, stored) = rebuild(&store, &sc, planner, &clock)?;
        let replay_seconds = t0.elapsed().as_secs_f64();
        resume(&mut core, &mut store, &clock)?;
        let revision_mismatches = stored
            .iter()
            .filter(|(id, rev)| {
                core.robot_index(id)
                    .is_none_or(|r| core.revision(r) != *rev)
            })
            .map(|(id, _)| id.clone())
            .collect();
        let creds = Credentials::default();
        for row in store.credentials()? {
            if let Some(c) = Caller::from_row(&row.role, &row.subject) {
                creds.insert(row.hash, c);
            }
        }
        let answers = store
            .answers()?
            .into_iter()
            .map(|a| ((a.person.clone(), a.key.clone()), a))
            .collect();
        let (rev_tx, revisions) = watch::channel(Arc::new(core.revisions()));
        let (events, _) = broadcast::channel(4096);
        let (tx, rx) = mpsc::channel();
        let times = Arc::new(Mutex::new(EngineTimes::default()));
        let worker = Worker {
            core,
            store,
            answers,
            clock: clock.clone(),
            creds: creds.clone(),
            rev_tx,
            events: events.clone(),
            tick,
            scenario: sc,
            planner,
            checkpoint_stop,
            times: Arc::clone(&times),
            frozen: None,
        };
        std::thread::Builder::new()
            .name("baton-engine".into())
            .spawn(move || worker.run(rx))
            .map_err(|e| OpenError::Scenario(format!("cannot start the engine thread: {e}")))?;
        Ok(Opened {
            engine: Engine {
                tx,
                revisions,
                events,
                creds,
                clock,
                planner,
                times,
                closing: Arc::new(watch::channel(false).0),
            },
            new_operator_token,
            new_robot_tokens,
            replayed,
            replay_seconds,
            revision_mismatches,
        })
    }

    /// Runs `f` on the engine thread; its result is released once the batch it ran in has
    /// committed.
    ///
    /// # Errors
    /// 503 when the commit failed or the engine has stopped.
    pub async fn call<R, F>(&self, f: F) -> Result<R, ApiError>
    where
        R: Send + 'static,
        F: FnOnce(&mut Ctx<'_>) -> R + Send + 'static,
    {
        let (tx, rx) = oneshot::channel();
        let job: Job = Box::new(move |ctx: &mut Ctx<'_>| {
            let r = f(ctx);
            ctx.defer(Box::new(move |ok| {
                let _ = tx.send(ok.then_some(r));
            }));
        });
        let stopped = || {
            ApiError::new(
                axum::http::StatusCode::SERVICE_UNAVAILABLE,
                crate::error::code::SHUTTING_DOWN,
                "",
                "the server is shutting down",
            )
        };
        let sent = self.clock.now();
        self.tx.send(Msg::Run(job, sent)).map_err(|_| stopped())?;
        match rx.await {
            Ok(Some(r)) => Ok(r),
            Ok(None) => Err(ApiError::store(
                "the store could not commit; nothing was done (retry with the same Idempotency-Key)",
            )),
            Err(_) => Err(stopped()),
        }
    }

    /// Like [`Engine::call`] for a job that itself returns a `Result`.
    ///
    /// # Errors
    /// The job's error, or 503.
    pub async fn run<T, F>(&self, f: F) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce(&mut Ctx<'_>) -> Result<T, ApiError> + Send + 'static,
    {
        self.call(f).await?
    }

    /// Asks the engine thread to stop after the jobs already queued.
    pub fn stop(&self) {
        let _ = self.tx.send(Msg::Stop);
    }

    /// Ticks the planner now (tests; the engine also ticks by itself).
    ///
    /// # Errors
    /// 503.
    pub async fn tick(&self) -> Result<(), ApiError> {
        self.run(|ctx| ctx.apply(Op::Tick).map(|_| ())).await
    }
}

impl Worker {
    /// Stops the engine's clock: from now on every job runs at the time of the pause, so the
    /// planner sees no time pass (nobody falls late or silent) while the server shuts down.
    fn pause(&mut self) {
        if self.frozen.is_none() {
            self.frozen = Some(self.clock.now());
        }
    }

    fn run(mut self, rx: mpsc::Receiver<Msg>) {
        let mut last_tick = Instant::now();
        let mut jobs: std::collections::VecDeque<(f64, Job)> = std::collections::VecDeque::new();
        let mut stop = false;
        loop {
            let wait = self.tick.saturating_sub(last_tick.elapsed());
            if jobs.is_empty() && !stop {
                match rx.recv_timeout(wait) {
                    Ok(Msg::Run(j, t)) => jobs.push_back((t, j)),
                    Ok(Msg::Pause) => self.pause(),
                    Ok(Msg::Stop) => stop = true,
                    Err(mpsc::RecvTimeoutError::Timeout) => {}
                    Err(mpsc::RecvTimeoutError::Disconnected) => stop = true,
                }
            }
            while !stop && jobs.len() < MAX_BATCH {
                match rx.try_recv() {
                    Ok(Msg::Run(j, t)) => jobs.push_back((t, j)),
                    Ok(Msg::Pause) => self.pause(),
                    Ok(Msg::Stop) => stop = true,
                    Err(_) => break,
                }
            }
            let tick = self.frozen.is_none() && last_tick.elapsed() >= self.tick;
            // Jobs may still wait in the channel past a full queue: no tick then.
            let backlog = jobs.len() >= MAX_BATCH;
            let work = !jobs.is_empty() || tick;
            if work && self.batch(&mut jobs, tick && !backlog) {
                last_tick = Instant::now();
            }
            // Stop once every job queued before the stop has run.
            if stop && jobs.is_empty() {
                return;
            }
        }
    }

    /// Runs queued jobs from the front in one transaction until [`BATCH_SLICE`] is spent (at
    /// least one job), then, with `tick`, ticks the planner unless a job sent before the batch
    /// began is still queued (see [`Worker::may_tick`]); commits, and releases their answers.
    /// Returns whether it ticked.
    fn batch(&mut self, jobs: &mut std::collections::VecDeque<(f64, Job)>, tick: bool) -> bool {
        let started = Instant::now();
        let ticked = self.batch_inner(jobs, tick, started);
        if let Ok(mut t) = self.times.lock() {
            t.batches.add(started.elapsed().as_secs_f64());
        }
        ticked
    }

    /// Whether a tick at server time `now` may judge silence: only when every job sent before
    /// `now` has run. A report still queued (held up behind slow planning) was heard before
    /// `now`, and the tick would take its robot for silent; so the tick waits for the queue to
    /// reach jobs sent after `now`, which every batch moves towards (it runs at least one job).
    fn may_tick(jobs: &std::collections::VecDeque<(f64, Job)>, now: f64) -> bool {
        jobs.front().is_none_or(|&(sent, _)| sent > now)
    }

    fn batch_inner(
        &mut self,
        jobs: &mut std::collections::VecDeque<(f64, Job)>,
        tick: bool,
        started: Instant,
    ) -> bool {
        let now = self.frozen.unwrap_or_else(|| self.clock.now());
        let Ok(batch) = self.store.begin() else {
            // Cannot even start a transaction: run nothing, answer nothing (senders see 503).
            jobs.clear();
            return false;
        };
        let mut ctx = Ctx {
            core: &mut self.core,
            batch: &batch,
            answers: &mut self.answers,
            now,
            deferred: Vec::new(),
            creds: Vec::new(),
            events: Vec::new(),
            failed: None,
            times: &self.times,
        };
        while let Some((sent, job)) = jobs.pop_front() {
            // At the time it was sent (a shutdown's frozen clock caps it).
            ctx.now = sent.min(now);
            job(&mut ctx);
            if started.elapsed() >= BATCH_SLICE {
                break;
            }
        }
        ctx.now = now;
        let ticked = tick && Self::may_tick(jobs, now);
        if ticked {
            if let Err(e) = ctx.apply(Op::Tick) {
                tracing::warn!("tick failed: {e}");
            }
        }
        let Ctx {
            deferred,
            creds,
            events,
            failed,
            ..
        } = ctx;
        let ok = match failed {
            Some(why) => {
                tracing::error!("store write failed: {why}");
                drop(batch);
                false
            }
            None => {
                let started = Instant::now();
                let committed = batch.commit();
                if let Ok(mut t) = self.times.lock() {
                    t.commits.add(started.elapsed().as_secs_f64());
                }
                match committed {
                    Ok(()) => true,
                    Err(e) => {
                        tracing::error!("commit failed: {e}");
                        false
                    }
                }
            }
        };
        if ok {
            for (h, c) in creds {
                self.creds.insert(h, c);
            }
            let _ = self.rev_tx.send(Arc::new(self.core.revisions()));
            for e in events {
                let _ = self.events.send(e);
            }
        } else {
            // Undo the batch in memory: rebuild from what the store holds.
            match rebuild(&self.store, &self.scenario, self.planner, &self.clock) {
                Ok((core, _, _)) => self.core = core,
                Err(e) => tracing::error!("rebuild after a failed commit failed: {e}"),
            }
            self.answers = self
                .store
                .answers()
                .unwrap_or_default()
                .into_iter()
                .map(|a| ((a.person.clone(), a.key.clone()), a))
                .collect();
        }
        for d in deferred {
            d(ok);
        }
        ticked
    }
}
