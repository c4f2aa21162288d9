//! Every item ends in exactly one outcome: delivered, rejected, cancelled, or (histories) lost.

use super::custody::Custody;
use super::resolve::Run;
use super::{unservable, Ctx, Rule};
use crate::format::plan::ActionKindWire;
use crate::model::{ItemIdx, RobotIdx, WindowKind};

/// Checks the outcome lists (`rejected`, `cancelled`, `lost`) against what the actions did.
pub(super) fn check(ctx: &mut Ctx<'_>, runs: &[Run<'_>], custody: &Custody) {
    let sc = ctx.sc;
    let plan = ctx.plan;
    let n = sc.items.len();
    let outcomes = Outcomes {
        rejected: membership(ctx, "rejected", &plan.rejected, n),
        cancelled: membership(ctx, "cancelled", &plan.cancelled, n),
        // In a plan `lost` is a format error (reported when resolving); do not count it twice.
        lost: if ctx.history() {
            membership(ctx, "lost", &plan.lost, n)
        } else {
            vec![false; n]
        },
    };
    let soft_rejected =
        (0..n).any(|m| outcomes.rejected[m] && ctx.sc.window_kind(m) != WindowKind::Hard);
    let groups = if soft_rejected && !ctx.history() {
        unservable::groups(ctx)
    } else {
        Vec::new()
    };
    for m in 0..n {
        check_item(ctx, m, &outcomes, custody, &groups);
    }
    if !ctx.history() {
        return;
    }
    check_lost(ctx, runs, custody, &outcomes.lost);
    check_returns(ctx, runs, &outcomes.cancelled);
}

/// Per item, the outcome lists it is in.
struct Outcomes {
    rejected: Vec<bool>,
    cancelled: Vec<bool>,
    lost: Vec<bool>,
}

/// Item `m` ends in exactly one outcome, and only in one it may have.
fn check_item(
    ctx: &mut Ctx<'_>,
    m: ItemIdx,
    outcomes: &Outcomes,
    custody: &Custody,
    groups: &[RobotIdx],
) {
    let sc = ctx.sc;
    let id = &sc.items[m].id;
    let Outcomes {
        rejected,
        cancelled,
        lost,
    } = outcomes;
    if rejected[m] {
        check_rejection(ctx, m, groups);
    }
    if cancelled[m] && !ctx.history() && custody.touched[m] {
        ctx.push(
            Rule::Accounting,
            None,
            Some(id),
            None,
            format!("item {id} is cancelled but still has actions in the plan"),
        );
    }
    let held: Vec<&str> = [
        (custody.delivered[m], "delivered"),
        (rejected[m], "rejected"),
        (cancelled[m], "cancelled"),
        (lost[m], "lost"),
    ]
    .into_iter()
    .filter_map(|(yes, name)| yes.then_some(name))
    .collect();
    match held.len() {
        1 => {}
        0 => {
            let options = if ctx.history() {
                "delivered, rejected, lost or cancelled"
            } else {
                "delivered, rejected or cancelled"
            };
            ctx.push(
                Rule::Accounting,
                None,
                Some(id),
                None,
                format!("item {id} is not accounted for: it must be {options}"),
            );
        }
        _ => ctx.push(
            Rule::Accounting,
            None,
            Some(id),
            None,
            format!(
                "item {id} is {} at once; it must be exactly one",
                held.join(" and ")
            ),
        ),
    }
}

/// A rejected item `m` may be rejected. Online, an item can also be refused because no working
/// robot is left to carry it, whatever its windows; a plan may only reject hard-window items,
/// and items no plan of its kind could deliver (`unservable`), unless it was made under an
/// admission limit ([`super::CheckOptions::admission`]), which may have refused any item.
fn check_rejection(ctx: &mut Ctx<'_>, m: ItemIdx, groups: &[RobotIdx]) {
    let sc = ctx.sc;
    if sc.window_kind(m) == WindowKind::Hard
        || ctx.history()
        || ctx.admission
        || unservable::provably_unservable(ctx, groups, m)
    {
        return;
    }
    let id = &sc.items[m].id;
    let without = if ctx.transfers {
        ""
    } else {
        " without transfers"
    };
    ctx.push(
        Rule::Accounting,
        None,
        Some(id),
        None,
        format!(
            "item {id} is rejected but only hard-window items, or items no plan{without} can \
             deliver, may be rejected"
        ),
    );
}

/// Histories: `lost` lists exactly the items aboard a robot when it died.
fn check_lost(ctx: &mut Ctx<'_>, runs: &[Run<'_>], custody: &Custody, lost: &[bool]) {
    let sc = ctx.sc;
    let n = sc.items.len();
    let mut held_by_dead = vec![false; n];
    for (ri, run) in runs.iter().enumerate().filter(|(_, r)| r.dead()) {
        for &m in &custody.held_at_end[ri] {
            held_by_dead[m] = true;
            if !lost[m] {
                let id = &sc.items[m].id;
                ctx.push(
                    Rule::Accounting,
                    Some(run.id),
                    Some(id),
                    None,
                    format!(
                        "robot {} died holding item {id}, which is not listed in lost",
                        run.id
                    ),
                );
            }
        }
    }
    for (m, item) in sc.items.iter().enumerate() {
        if lost[m] && !held_by_dead[m] {
            let id = &item.id;
            ctx.push(
                Rule::Accounting,
                None,
                Some(id),
                None,
                format!("item {id} is listed in lost but no robot died holding it"),
            );
        }
    }
}

/// Histories: every returned item is listed in `cancelled`.
fn check_returns(ctx: &mut Ctx<'_>, runs: &[Run<'_>], cancelled: &[bool]) {
    let sc = ctx.sc;
    for run in runs {
        for a in &run.acts {
            if let (ActionKindWire::Return, Some(m)) = (a.kind, a.item) {
                if !cancelled[m] {
                    let what = format!(
                        "item {} is returned but not listed in cancelled",
                        sc.items[m].id
                    );
                    ctx.at(Rule::Accounting, run, a, what);
                }
            }
        }
    }
}

/// Marks the items a list names, reporting unknown ids and repeats.
fn membership(ctx: &mut Ctx<'_>, list: &str, ids: &[String], n: usize) -> Vec<bool> {
    let mut member = vec![false; n];
    for id in ids {
        match ctx.item_index(id) {
            None => ctx.push(
                Rule::Accounting,
                None,
                Some(id),
                None,
                format!("{list} names item {id}, which is not in the scenario"),
            ),
            Some(m) if member[m] => ctx.push(
                Rule::Accounting,
                None,
                Some(id),
                None,
                format!("{list} names item {id} more than once"),
            ),
            Some(m) => member[m] = true,
        }
    }
    member
}
