//! The independent checker: the project's referee for plans and executed histories.
//!
//! [`check`] validates a planned schedule ([`PlanFile`]) against its [`Scenario`];
//! [`check_history`] validates what robots actually did. Both return a [`Report`] with *every*
//! violation found (never only the first) and the [`Summary`] recomputed from the actions alone.
//!
//! The checker shares no code with the planner: it reads only the domain model
//! ([`crate::model`]), map distances ([`crate::map::Map`]) and the wire types of
//! [`crate::format::plan`]. A bug in the temporal network or the auction therefore cannot hide
//! itself here.
//!
//! # Rules
//! Each [`Violation`] carries a [`Rule`]:
//! - [`Rule::Format`]: the format tag, non-finite numbers, missing `item`/`partner` fields, and
//!   history-only fields (`visit`, `return`, `died_at`, `lost`) in a plan.
//! - [`Rule::Framing`]: each robot's plan appears once and runs `start … end`; start at the robot's
//!   start node at `available_from`; end at its station (wildcard `null` iff it has none) no later
//!   than `end_latest`; no start/end in the middle; unknown or missing robots.
//! - [`Rule::Carried`]: items aboard at the start are `carried: true` retrieves right after
//!   `start`, at the start node and time; the flag nowhere else.
//! - [`Rule::Travel`]: `b.time ≥ a.time + a.duration + dist(a, b) / speed` for consecutive actions
//!   (`dist` in the robot's zone when it has one).
//! - [`Rule::Location`]: unknown node names; retrieve at pickup, deliver at dropoff, return at
//!   pickup, transfers at a transfer point (when the scenario restricts them); only `end` may be
//!   the wildcard.
//! - [`Rule::Duration`]: each action's duration is the one the scenario prescribes.
//! - [`Rule::TransferMatch`]: each send has exactly one receive (same item, swapped partners,
//!   equal time, location and duration — at a station the receive comes any time once the send
//!   is done, or in a history also together with it), paired in order when a pair repeats.
//!   In a plan checked without transfers, any transfer action breaks this rule.
//! - [`Rule::Route`]: one retrieve and one deliver per delivered item, joined by an unbroken
//!   custody chain of hand-overs; nobody hands over or delivers what they do not hold, or ends
//!   holding an item; item ids must exist.
//! - [`Rule::Capacity`]: the load aboard never exceeds the robot's capacity.
//! - [`Rule::Window`]: item time windows (see below for histories).
//! - [`Rule::Accounting`]: every item is in exactly one outcome (delivered, rejected, …).
//! - [`Rule::Cost`]: the file's summary equals the recomputed one.
//! - [`Rule::Zone`]: a zone-bound robot acts only at nodes of its zone, and every leg it drives
//!   joins two of them inside the zone (the zone's induced subgraph, recomputed here). For a
//!   zoned robot, [`Rule::Travel`] and the recomputed distance use that zone distance.
//!
//! # Tolerances
//! Times and costs compare with `eps = 1e-9 · max(1, |x|, |y|)` for the two values `x`, `y`
//! compared: `x ≥ y` holds when `x ≥ y − eps`, equality when `|x − y| ≤ eps`. Counts compare
//! exactly.
//!
//! # Plans and histories
//! A plan ([`check`]) must account for every item as delivered, rejected (hard windows only, or
//! an item no plan can deliver: too large for every robot, or no chain of zones joins its ends)
//! or cancelled; a cancelled item in a plan has no actions (plans have no `return`). A plan
//! made without transfers ([`check_with`], [`CheckOptions::transfers`] off) must have no
//! hand-over, and may also reject a soft-window item no single robot can carry inside its
//! zone.
//!
//! An executed history ([`check_history`]) follows the same rules, with these differences:
//! - `visit` actions (a node passed or turned at; no item, any duration ≥ 0) count toward distance
//!   and travel feasibility.
//! - `return` takes a cancelled item back to its pickup and ends its custody; the item must be
//!   listed in `cancelled`.
//! - A robot with `died_at` has no `end`; all its actions start at or before `died_at`, and
//!   whatever it held then must be listed in `lost`. An action listed in a history counts as done.
//! - Every item is exactly one of delivered, rejected, lost or cancelled; a cancelled item may have
//!   a partial route (retrieved, then returned) or none. Any item may be rejected, whatever its
//!   windows: online, a request can find no working robot left to carry it.
//! - Upper time bounds are not violations, because real delays can push any action late: a
//!   hard-window deliver after `latest` counts as lateness in the summary (`lateness`,
//!   `late_items`) exactly as a soft one does; `pickup_latest` and `end_latest` are not enforced.
//!   Lower bounds (`earliest`, `dropoff_earliest`) and travel feasibility still are.

mod accounting;
mod actions;
mod cost;
mod custody;
mod framing;
mod resolve;
mod transfers;
mod unservable;
mod zone;

use crate::format::plan::{ActionKindWire, PlanFile, Summary};
use crate::model::{ItemIdx, RobotIdx, Scenario};
use std::collections::HashMap;
use std::fmt;

/// Checks a planned schedule against its scenario (a plan that may use transfers).
pub fn check(sc: &Scenario, plan: &PlanFile) -> Report {
    run(sc, plan, Mode::Plan, CheckOptions::default())
}

/// Checks a planned schedule made under `opts` (see [`CheckOptions`]).
pub fn check_with(sc: &Scenario, plan: &PlanFile, opts: CheckOptions) -> Report {
    run(sc, plan, Mode::Plan, opts)
}

/// Checks an executed history (with `visit`, `return`, dead robots, lost and cancelled items)
/// against its scenario. See the module documentation for how it differs from [`check`].
pub fn check_history(sc: &Scenario, plan: &PlanFile) -> Report {
    run(sc, plan, Mode::History, CheckOptions::default())
}

/// What a plan was allowed to do, which changes what it may reject.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CheckOptions {
    /// Hand-overs were allowed (the default). Off (`baton solve --no-transfers`, checked with
    /// `baton check --no-transfers`): the plan must have no transfer action, and it may
    /// reject a soft-window item that no single robot can carry from pickup to dropoff inside
    /// its zone (a cross-zone item), which no plan without transfers can deliver.
    pub transfers: bool,
    /// The plan was made online under an admission limit
    /// ([`crate::online::PlannerConfig::max_waiting_per_robot`]; on by default in `baton
    /// serve`): any item may have been refused when it was requested, whatever its windows,
    /// because the fleet's backlog was full then, which the plan alone does not show. Its
    /// rejections are not judged; every other rule is. Off by default.
    pub admission: bool,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions {
            transfers: true,
            admission: false,
        }
    }
}

/// The outcome of a check.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Every violation found, in the order the rules ran.
    pub violations: Vec<Violation>,
    /// The summary recomputed from the actions (never copied from the file).
    pub summary: Summary,
}

impl Report {
    /// True when no rule is violated.
    pub fn is_valid(&self) -> bool {
        self.violations.is_empty()
    }
    /// The violations of one rule.
    pub fn of_rule(&self, rule: Rule) -> impl Iterator<Item = &Violation> {
        self.violations.iter().filter(move |v| v.rule == rule)
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_valid() {
            return writeln!(f, "valid");
        }
        writeln!(f, "{} violation(s):", self.violations.len())?;
        for v in &self.violations {
            writeln!(f, "  {v}")?;
        }
        Ok(())
    }
}

/// One broken rule, located as precisely as the rule allows.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// Which rule.
    pub rule: Rule,
    /// The robot whose plan is at fault, when there is one.
    pub robot: Option<String>,
    /// The item concerned, when there is one.
    pub item: Option<String>,
    /// Index of the action in the robot's `actions` (0-based), when one action is at fault.
    pub action: Option<usize>,
    /// What is wrong, naming the robot, item and action involved.
    pub message: String,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}] {}", self.rule, self.message)
    }
}

/// The rule a [`Violation`] breaks (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Rule {
    /// The file itself: format tag, non-finite numbers, missing or misplaced fields.
    Format,
    /// Which robots have plans, and start/end framing of each.
    Framing,
    /// Items aboard at the start (`carried` retrieves).
    Carried,
    /// An item's custody chain from retrieve to deliver.
    Route,
    /// Travel-time feasibility between consecutive actions.
    Travel,
    /// Pairing of transfer sends and receives.
    TransferMatch,
    /// Robot capacity.
    Capacity,
    /// Item time windows.
    Window,
    /// Action durations.
    Duration,
    /// Action locations and node names.
    Location,
    /// Every item in exactly one outcome.
    Accounting,
    /// The file's summary against the recomputed one.
    Cost,
    /// Zone-bound robots: actions inside the zone, legs drivable inside it.
    Zone,
}

impl Rule {
    /// The rule's snake_case name (also its `Display`).
    pub fn name(self) -> &'static str {
        match self {
            Rule::Format => "format",
            Rule::Framing => "framing",
            Rule::Carried => "carried",
            Rule::Route => "route",
            Rule::Travel => "travel",
            Rule::TransferMatch => "transfer_match",
            Rule::Capacity => "capacity",
            Rule::Window => "window",
            Rule::Duration => "duration",
            Rule::Location => "location",
            Rule::Accounting => "accounting",
            Rule::Cost => "cost",
            Rule::Zone => "zone",
        }
    }
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which kind of file is being checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Plan,
    History,
}

/// The shared state of one check: inputs and the violations found so far.
struct Ctx<'a> {
    sc: &'a Scenario,
    plan: &'a PlanFile,
    mode: Mode,
    /// [`CheckOptions::transfers`].
    transfers: bool,
    /// [`CheckOptions::admission`].
    admission: bool,
    /// Id → index, so resolving a large file stays linear.
    robot_ids: HashMap<&'a str, RobotIdx>,
    item_ids: HashMap<&'a str, ItemIdx>,
    /// Zoned robots' distances, recomputed here ([`zone::ZoneDists`]).
    zones: zone::ZoneDists,
    out: Vec<Violation>,
}

impl<'a> Ctx<'a> {
    fn new(sc: &'a Scenario, plan: &'a PlanFile, mode: Mode, opts: CheckOptions) -> Self {
        // First occurrence wins, as in `Scenario::robot_index` / `item_index`.
        let mut robot_ids = HashMap::new();
        for (i, r) in sc.robots.iter().enumerate() {
            robot_ids.entry(r.id.as_str()).or_insert(i);
        }
        let mut item_ids = HashMap::new();
        for (i, m) in sc.items.iter().enumerate() {
            item_ids.entry(m.id.as_str()).or_insert(i);
        }
        Ctx {
            sc,
            plan,
            mode,
            transfers: opts.transfers,
            admission: opts.admission,
            robot_ids,
            item_ids,
            zones: zone::ZoneDists::new(sc),
            out: Vec::new(),
        }
    }

    fn robot_index(&self, id: &str) -> Option<RobotIdx> {
        self.robot_ids.get(id).copied()
    }

    fn item_index(&self, id: &str) -> Option<ItemIdx> {
        self.item_ids.get(id).copied()
    }

    fn history(&self) -> bool {
        self.mode == Mode::History
    }

    /// Records a violation; `message` should already name the robot and item.
    fn push(
        &mut self,
        rule: Rule,
        robot: Option<&str>,
        item: Option<&str>,
        action: Option<usize>,
        message: String,
    ) {
        self.out.push(Violation {
            rule,
            robot: robot.map(str::to_owned),
            item: item.map(str::to_owned),
            action,
            message,
        });
    }

    /// Records a violation about one action, prefixing the message with where it is.
    fn at(&mut self, rule: Rule, run: &resolve::Run<'_>, act: &resolve::Act<'_>, what: String) {
        let message = format!("{}: {what}", describe(run, act));
        self.push(rule, Some(run.id), act.item_name, Some(act.pos), message);
    }
}

/// `robot r1, action 3 (deliver of item m2)`.
fn describe(run: &resolve::Run<'_>, act: &resolve::Act<'_>) -> String {
    match act.item_name {
        Some(m) => format!(
            "robot {}, action {} ({} of item {m})",
            run.id,
            act.pos,
            kind_name(act.kind)
        ),
        None => format!(
            "robot {}, action {} ({})",
            run.id,
            act.pos,
            kind_name(act.kind)
        ),
    }
}

/// The wire name of an action kind.
fn kind_name(kind: ActionKindWire) -> &'static str {
    match kind {
        ActionKindWire::Start => "start",
        ActionKindWire::Retrieve => "retrieve",
        ActionKindWire::Deliver => "deliver",
        ActionKindWire::TransferSend => "transfer_send",
        ActionKindWire::TransferReceive => "transfer_receive",
        ActionKindWire::Visit => "visit",
        ActionKindWire::Return => "return",
        ActionKindWire::End => "end",
    }
}

/// The comparison tolerance for two values: `1e-9 · max(1, |x|, |y|)`.
#[inline]
fn tol(x: f64, y: f64) -> f64 {
    1e-9 * 1f64.max(x.abs()).max(y.abs())
}

/// `x ≥ y` within tolerance.
#[inline]
fn geq(x: f64, y: f64) -> bool {
    x == y || x >= y - tol(x, y)
}

/// `x ≤ y` within tolerance.
#[inline]
fn leq(x: f64, y: f64) -> bool {
    geq(y, x)
}

/// `x = y` within tolerance.
#[inline]
fn close(x: f64, y: f64) -> bool {
    x == y || (x - y).abs() <= tol(x, y)
}

fn run(sc: &Scenario, plan: &PlanFile, mode: Mode, opts: CheckOptions) -> Report {
    let mut ctx = Ctx::new(sc, plan, mode, opts);
    let runs = resolve::resolve(&mut ctx);
    for r in &runs {
        framing::check_run(&mut ctx, r);
        actions::check_run(&mut ctx, r);
        zone::check_run(&mut ctx, r);
    }
    unservable::check_no_transfers(&mut ctx, &runs);
    let matching = transfers::match_transfers(&mut ctx, &runs);
    let custody = custody::trace(&mut ctx, &runs, &matching);
    accounting::check(&mut ctx, &runs, &custody);
    let summary = cost::recompute(&ctx, &runs, &matching);
    cost::compare(&mut ctx, &summary);
    Report {
        violations: ctx.out,
        summary,
    }
}
