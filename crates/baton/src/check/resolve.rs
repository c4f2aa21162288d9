//! Turns the wire file into resolved runs (robot, node and item indices), reporting the file's
//! format errors, unknown names and the robot list's framing on the way.

use super::{kind_name, Ctx, Mode, Rule};
use crate::format::plan::{ActionEntry, ActionKindWire, PLAN_FORMAT};
use crate::map::NodeId;
use crate::model::{ItemIdx, RobotIdx};
use crate::units::Dist;

/// Where an action happens.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Loc {
    /// `null`: zero distance from everywhere.
    Wild,
    /// A known node.
    Node(NodeId),
    /// A name the map does not know (already reported); legs to it are not checked.
    Unknown,
}

impl Loc {
    /// Distance robot `r` drives on the leg `a → b` (in its zone when it has one); `None`
    /// when either end is unknown.
    pub(super) fn leg(ctx: &Ctx<'_>, r: RobotIdx, a: Loc, b: Loc) -> Option<Dist> {
        match (a, b) {
            (Loc::Unknown, _) | (_, Loc::Unknown) => None,
            (Loc::Node(x), Loc::Node(y)) => Some(ctx.zones.leg(ctx.sc, r, x, y)),
            _ => Some(Dist::ZERO),
        }
    }
}

/// One action with its names resolved.
#[derive(Clone, Debug)]
pub(super) struct Act<'p> {
    /// Index in the robot's `actions`.
    pub pos: usize,
    pub kind: ActionKindWire,
    /// The item, when the id is known.
    pub item: Option<ItemIdx>,
    /// The item id as written.
    pub item_name: Option<&'p str>,
    /// The transfer partner, when the id is known.
    pub partner: Option<RobotIdx>,
    /// The partner id as written.
    pub partner_name: Option<&'p str>,
    pub loc: Loc,
    pub time: f64,
    pub dur: f64,
    /// Time and duration are finite; time comparisons are skipped otherwise.
    pub timed: bool,
    pub carried: bool,
}

impl Act<'_> {
    /// The action moves an item (retrieve, deliver, transfer or return).
    pub(super) fn moves_item(&self) -> bool {
        needs_item(self.kind)
    }
    /// The action is a transfer half.
    pub(super) fn is_transfer(&self) -> bool {
        matches!(
            self.kind,
            ActionKindWire::TransferSend | ActionKindWire::TransferReceive
        )
    }
}

/// One scenario robot's plan (first occurrence in the file), resolved.
#[derive(Clone, Debug)]
pub(super) struct Run<'p> {
    pub robot: RobotIdx,
    pub id: &'p str,
    /// Histories only: when it died (`None` in plans, whatever the file says).
    pub died_at: Option<f64>,
    pub acts: Vec<Act<'p>>,
}

impl Run<'_> {
    /// Died during the run (histories only).
    pub(super) fn dead(&self) -> bool {
        self.died_at.is_some()
    }
}

fn needs_item(kind: ActionKindWire) -> bool {
    use ActionKindWire::*;
    matches!(
        kind,
        Retrieve | Deliver | TransferSend | TransferReceive | Return
    )
}

/// Resolves every scenario robot's plan; unknown and repeated robots are reported and dropped.
pub(super) fn resolve<'p>(ctx: &mut Ctx<'p>) -> Vec<Run<'p>> {
    let plan = ctx.plan;
    check_header(ctx);
    let mut seen = vec![false; ctx.sc.robots.len()];
    let mut runs = Vec::new();
    for rp in &plan.robots {
        let id = rp.id.as_str();
        let Some(robot) = ctx.robot_index(id) else {
            ctx.push(
                Rule::Framing,
                Some(id),
                None,
                None,
                format!("robot {id} has a plan but is not in the scenario"),
            );
            continue;
        };
        if seen[robot] {
            ctx.push(
                Rule::Framing,
                Some(id),
                None,
                None,
                format!("robot {id} has more than one plan; only the first is checked"),
            );
            continue;
        }
        seen[robot] = true;
        let died_at = died_at(ctx, id, rp.died_at);
        let acts = rp
            .actions
            .iter()
            .enumerate()
            .map(|(pos, e)| resolve_action(ctx, id, pos, e))
            .collect();
        runs.push(Run {
            robot,
            id,
            died_at,
            acts,
        });
    }
    report_unplanned(ctx, &seen);
    runs
}

/// The file's format tag, and `lost` only in histories.
fn check_header(ctx: &mut Ctx<'_>) {
    let plan = ctx.plan;
    if plan.format != PLAN_FORMAT {
        ctx.push(
            Rule::Format,
            None,
            None,
            None,
            format!("format is {:?}, expected {PLAN_FORMAT:?}", plan.format),
        );
    }
    if ctx.mode == Mode::Plan && !plan.lost.is_empty() {
        ctx.push(
            Rule::Format,
            None,
            None,
            None,
            format!(
                "a plan lists lost items ({}); only histories may",
                plan.lost.join(", ")
            ),
        );
    }
}

/// A robot's `died_at`: kept in histories when finite, reported in plans.
fn died_at(ctx: &mut Ctx<'_>, id: &str, died_at: Option<f64>) -> Option<f64> {
    match (ctx.mode, died_at) {
        (_, None) => None,
        (Mode::Plan, Some(t)) => {
            ctx.push(
                Rule::Format,
                Some(id),
                None,
                None,
                format!("robot {id} has died_at {t} in a plan; only histories may"),
            );
            None
        }
        (Mode::History, Some(t)) if !t.is_finite() => {
            ctx.push(
                Rule::Format,
                Some(id),
                None,
                None,
                format!("robot {id} has a non-finite died_at"),
            );
            None
        }
        (Mode::History, Some(t)) => Some(t),
    }
}

/// Every scenario robot needs a plan.
fn report_unplanned(ctx: &mut Ctx<'_>, seen: &[bool]) {
    for (r, robot) in ctx.sc.robots.iter().enumerate() {
        if !seen[r] {
            ctx.push(
                Rule::Framing,
                Some(&robot.id),
                None,
                None,
                format!("robot {} has no plan", robot.id),
            );
        }
    }
}

fn resolve_action<'p>(ctx: &mut Ctx<'p>, robot: &str, pos: usize, e: &'p ActionEntry) -> Act<'p> {
    use ActionKindWire::*;
    let kind = e.kind;
    let item_name = e.item.as_deref();
    let partner_name = e.partner.as_deref();
    let here = |what: &str| match item_name {
        Some(m) => format!(
            "robot {robot}, action {pos} ({} of item {m}): {what}",
            kind_name(kind)
        ),
        None => format!("robot {robot}, action {pos} ({}): {what}", kind_name(kind)),
    };
    let mut problems: Vec<(Rule, String)> = Vec::new();

    if ctx.mode == Mode::Plan && matches!(kind, Visit | Return) {
        problems.push((
            Rule::Format,
            here("only executed histories may contain this action"),
        ));
    }
    if !e.time.is_finite() || !e.duration.is_finite() {
        problems.push((
            Rule::Format,
            here("time and duration must be finite numbers"),
        ));
    }

    let item_field = NameField {
        needed: needs_item(kind),
        noun: "item",
        missing: "has no item",
        forbidden: "must not name an item",
        unknown_rule: Rule::Route,
    };
    let item = resolve_name(
        &item_field,
        item_name,
        |m| ctx.item_index(m),
        &here,
        &mut problems,
    );
    let partner_field = NameField {
        needed: matches!(kind, TransferSend | TransferReceive),
        noun: "partner robot",
        missing: "has no partner",
        forbidden: "must not name a partner",
        unknown_rule: Rule::TransferMatch,
    };
    let partner = resolve_name(
        &partner_field,
        partner_name,
        |p| ctx.robot_index(p),
        &here,
        &mut problems,
    );
    let loc = resolve_loc(ctx, kind, e.location.as_deref(), &here, &mut problems);

    for (rule, message) in problems {
        ctx.push(rule, Some(robot), item_name, Some(pos), message);
    }
    Act {
        pos,
        kind,
        item,
        item_name,
        partner,
        partner_name,
        loc,
        time: e.time,
        dur: e.duration,
        timed: e.time.is_finite() && e.duration.is_finite(),
        carried: e.carried,
    }
}

/// How an action's item or partner field is checked.
struct NameField {
    /// The action's kind needs the field.
    needed: bool,
    /// What the field names, for "… is not in the scenario".
    noun: &'static str,
    /// The problem when a needed field is absent.
    missing: &'static str,
    /// The problem when a field the kind must not have is present.
    forbidden: &'static str,
    /// The rule a name the scenario does not know breaks.
    unknown_rule: Rule,
}

/// Resolves an item or partner name with `lookup`, noting its problems.
fn resolve_name<T>(
    field: &NameField,
    name: Option<&str>,
    lookup: impl FnOnce(&str) -> Option<T>,
    here: &dyn Fn(&str) -> String,
    problems: &mut Vec<(Rule, String)>,
) -> Option<T> {
    match (field.needed, name) {
        (true, None) => {
            problems.push((Rule::Format, here(field.missing)));
            None
        }
        (true, Some(n)) => {
            let found = lookup(n);
            if found.is_none() {
                let what = format!("{} {n} is not in the scenario", field.noun);
                problems.push((field.unknown_rule, here(&what)));
            }
            found
        }
        (false, Some(_)) => {
            problems.push((Rule::Format, here(field.forbidden)));
            None
        }
        (false, None) => None,
    }
}

/// Resolves an action's location; only `end` may be the wildcard.
fn resolve_loc(
    ctx: &Ctx<'_>,
    kind: ActionKindWire,
    location: Option<&str>,
    here: &dyn Fn(&str) -> String,
    problems: &mut Vec<(Rule, String)>,
) -> Loc {
    match location {
        None if kind == ActionKindWire::End => Loc::Wild,
        None => {
            problems.push((
                Rule::Location,
                here("has no location; only end may be the wildcard"),
            ));
            Loc::Unknown
        }
        Some(name) => match ctx.sc.map.node(name) {
            Some(n) => Loc::Node(n),
            None => {
                problems.push((Rule::Location, here(&format!("unknown node {name:?}"))));
                Loc::Unknown
            }
        },
    }
}
