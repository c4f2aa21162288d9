//! Who holds which item when: each robot's load in its own action order (capacity, releasing only
//! what it holds), then each item's custody chain across robots from its retrieve.

use super::resolve::{Act, Run};
use super::transfers::{At, Matching};
use super::{geq, kind_name, Ctx, Rule};
use crate::format::plan::ActionKindWire;
use crate::model::ItemIdx;
use std::collections::HashSet;

/// What the custody trace found, for the accounting.
#[derive(Debug)]
pub(super) struct Custody {
    /// Items each run still holds after its last action (for a dead robot: at its death).
    pub held_at_end: Vec<Vec<ItemIdx>>,
    /// Per item: it has at least one deliver action.
    pub delivered: Vec<bool>,
    /// Per item: it has at least one action of any kind.
    pub touched: Vec<bool>,
}

fn acquires(kind: ActionKindWire) -> bool {
    matches!(
        kind,
        ActionKindWire::Retrieve | ActionKindWire::TransferReceive
    )
}

fn releases(kind: ActionKindWire) -> bool {
    use ActionKindWire::*;
    matches!(kind, TransferSend | Deliver | Return)
}

/// Runs both traces.
pub(super) fn trace(ctx: &mut Ctx<'_>, runs: &[Run<'_>], matching: &Matching) -> Custody {
    let n = ctx.sc.items.len();
    let mut flagged: HashSet<At> = HashSet::new();
    let held_at_end = runs
        .iter()
        .enumerate()
        .map(|(ri, run)| per_robot(ctx, ri, run, &mut flagged))
        .collect();
    let mut by_item: Vec<Vec<At>> = vec![Vec::new(); n];
    for (ri, run) in runs.iter().enumerate() {
        for a in &run.acts {
            if let (Some(m), true) = (a.item, a.moves_item()) {
                by_item[m].push((ri, a.pos));
            }
        }
    }
    let mut delivered = vec![false; n];
    for (m, acts) in by_item.iter().enumerate() {
        delivered[m] = acts
            .iter()
            .any(|&(r, p)| runs[r].acts[p].kind == ActionKindWire::Deliver);
        chain(ctx, runs, matching, m, acts, &flagged);
    }
    let touched = by_item.iter().map(|a| !a.is_empty()).collect();
    Custody {
        held_at_end,
        delivered,
        touched,
    }
}

/// One robot's load in its own order. Returns what it holds after its last action.
fn per_robot(
    ctx: &mut Ctx<'_>,
    ri: usize,
    run: &Run<'_>,
    flagged: &mut HashSet<At>,
) -> Vec<ItemIdx> {
    let sc = ctx.sc;
    let capacity = u64::from(sc.robots[run.robot].capacity);
    let mut aboard: Vec<ItemIdx> = Vec::new();
    let mut load: u64 = 0;
    for a in &run.acts {
        let Some(m) = a.item else { continue };
        let size = u64::from(sc.items[m].size);
        let held = aboard.iter().position(|&x| x == m);
        if acquires(a.kind) {
            if held.is_some() {
                flagged.insert((ri, a.pos));
                ctx.at(
                    Rule::Route,
                    run,
                    a,
                    format!("robot {} already holds item {}", run.id, sc.items[m].id),
                );
                continue;
            }
            aboard.push(m);
            load += size;
            if load > capacity {
                let what = format!(
                    "load {load} aboard exceeds robot {}'s capacity {capacity}",
                    run.id
                );
                ctx.at(Rule::Capacity, run, a, what);
            }
        } else if releases(a.kind) {
            match held {
                Some(i) => {
                    aboard.swap_remove(i);
                    load -= size;
                }
                None => {
                    flagged.insert((ri, a.pos));
                    let what = format!(
                        "robot {} does not hold item {} at this point",
                        run.id, sc.items[m].id
                    );
                    ctx.at(Rule::Route, run, a, what);
                }
            }
        }
    }
    if !run.dead() {
        let still = if ctx.history() {
            "never delivered or returned"
        } else {
            "never delivered"
        };
        for &m in &aboard {
            let item = &sc.items[m].id;
            ctx.push(
                Rule::Route,
                Some(run.id),
                Some(item),
                None,
                format!(
                    "robot {} still holds item {item} after its last action ({still})",
                    run.id
                ),
            );
        }
    }
    aboard
}

/// Follows item `m` from its retrieve through hand-overs; reports repeats, hand-overs before the
/// holder had it, and releases off the chain (unless the per-robot trace already did).
fn chain(
    ctx: &mut Ctx<'_>,
    runs: &[Run<'_>],
    matching: &Matching,
    m: ItemIdx,
    acts: &[At],
    flagged: &HashSet<At>,
) {
    if acts.is_empty() {
        return;
    }
    let sc = ctx.sc;
    let item = &sc.items[m].id;
    let act = |at: At| -> &Act<'_> { &runs[at.0].acts[at.1] };
    let when = |at: At| {
        if act(at).timed {
            act(at).time
        } else {
            f64::INFINITY
        }
    };
    let mut retrieves: Vec<At> = acts
        .iter()
        .copied()
        .filter(|&at| act(at).kind == ActionKindWire::Retrieve)
        .collect();
    retrieves.sort_by(|&x, &y| when(x).total_cmp(&when(y)).then(x.cmp(&y)));
    let delivers: Vec<At> = acts
        .iter()
        .copied()
        .filter(|&at| act(at).kind == ActionKindWire::Deliver)
        .collect();
    for (what, list) in [("retrieved", &retrieves), ("delivered", &delivers)] {
        if let Some((&first, rest)) = list.split_first() {
            for &at in rest {
                let msg = format!(
                    "item {item} is {what} more than once (also by robot {} at action {})",
                    runs[first.0].id, first.1
                );
                ctx.at(Rule::Route, &runs[at.0], act(at), msg);
            }
        }
    }

    let on_chain = match retrieves.first() {
        None => {
            ctx.push(
                Rule::Route,
                None,
                Some(item),
                None,
                format!("item {item} is moved but never retrieved"),
            );
            HashSet::new()
        }
        Some(&start) => follow(ctx, runs, matching, m, start, flagged),
    };
    for &at in acts {
        let a = act(at);
        if releases(a.kind) && !on_chain.contains(&at) && !flagged.contains(&at) {
            let msg = format!(
                "robot {} cannot {} item {item}: the item's custody chain from its retrieve never \
                 reaches this action",
                runs[at.0].id,
                kind_name(a.kind)
            );
            ctx.at(Rule::Route, &runs[at.0], a, msg);
        }
    }
}

/// Follows item `m`'s custody from its first retrieve `start` through matched hand-overs, and
/// reports releases before the holder acquired it. Returns the actions on the chain.
fn follow(
    ctx: &mut Ctx<'_>,
    runs: &[Run<'_>],
    matching: &Matching,
    m: ItemIdx,
    start: At,
    flagged: &HashSet<At>,
) -> HashSet<At> {
    let sc = ctx.sc;
    let item = &sc.items[m].id;
    let mut on_chain: HashSet<At> = HashSet::new();
    on_chain.insert(start);
    let mut holder = start;
    loop {
        let run = &runs[holder.0];
        let next = run.acts[holder.1 + 1..].iter().find(|a| {
            a.item == Some(m) && releases(a.kind) && !flagged.contains(&(holder.0, a.pos))
        });
        let Some(rel) = next else { break };
        let rel_at = (holder.0, rel.pos);
        if !on_chain.insert(rel_at) {
            break;
        }
        let got = &run.acts[holder.1];
        if rel.timed && got.timed && !geq(rel.time, got.time) {
            let msg = format!(
                "at {}, before robot {} acquired item {item} at {}",
                rel.time, run.id, got.time
            );
            ctx.at(Rule::Route, run, rel, msg);
        }
        if rel.kind != ActionKindWire::TransferSend {
            break; // delivered or returned: custody ends
        }
        match matching.send_to_recv.get(&rel_at) {
            Some(&recv) if on_chain.insert(recv) => holder = recv,
            _ => break, // unmatched (reported) or a cycle
        }
    }
    on_chain
}
