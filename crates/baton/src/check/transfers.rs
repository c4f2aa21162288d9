//! Pairs each `transfer_send` with its `transfer_receive`.
//!
//! A send of item m by robot r to robot s is grouped with the receives of m from r in s's plan;
//! within a group the k-th send (in r's order) pairs with the k-th receive (in s's order), so the
//! same pair of robots may pass the same item back and forth. A pair agrees in item, location and
//! duration, and in time: simultaneous, except at a station (`map.stations`), where the receive
//! comes any time once the send is done (`t_receive ≥ t_send + duration`; in an executed
//! history, also hand to hand, both halves together).

use super::resolve::{Act, Run};
use super::{close, Ctx, Rule};
use crate::format::plan::ActionKindWire;
use crate::model::{ItemIdx, RobotIdx};
use std::collections::{BTreeMap, HashMap};

/// An action's address: (index into the runs, index into that run's actions).
pub(super) type At = (usize, usize);

/// The matched transfer pairs.
#[derive(Debug, Default)]
pub(super) struct Matching {
    /// Send → its receive.
    pub send_to_recv: HashMap<At, At>,
}

impl Matching {
    /// Number of send/receive pairs.
    pub(super) fn pairs(&self) -> usize {
        self.send_to_recv.len()
    }
}

#[derive(Default)]
struct Group {
    sends: Vec<At>,
    recvs: Vec<At>,
}

/// Matches sends with receives and checks each pair's time, location and duration.
pub(super) fn match_transfers(ctx: &mut Ctx<'_>, runs: &[Run<'_>]) -> Matching {
    let run_of: HashMap<RobotIdx, usize> =
        runs.iter().enumerate().map(|(i, r)| (r.robot, i)).collect();
    // (sender, receiver, item) → halves; BTreeMap so violations come out in a stable order.
    let mut groups: BTreeMap<(RobotIdx, RobotIdx, ItemIdx), Group> = BTreeMap::new();
    for (ri, run) in runs.iter().enumerate() {
        for a in run.acts.iter().filter(|a| a.is_transfer()) {
            let (Some(m), Some(p)) = (a.item, a.partner) else {
                continue;
            };
            if p == run.robot {
                ctx.at(
                    Rule::TransferMatch,
                    run,
                    a,
                    "a robot cannot transfer to itself".into(),
                );
                continue;
            }
            if !run_of.contains_key(&p) {
                let what = format!("partner robot {} has no plan", ctx.sc.robots[p].id);
                ctx.at(Rule::TransferMatch, run, a, what);
                continue;
            }
            if a.kind == ActionKindWire::TransferSend {
                groups
                    .entry((run.robot, p, m))
                    .or_default()
                    .sends
                    .push((ri, a.pos));
            } else {
                groups
                    .entry((p, run.robot, m))
                    .or_default()
                    .recvs
                    .push((ri, a.pos));
            }
        }
    }
    let mut matching = Matching::default();
    for g in groups.values() {
        for (&s, &r) in g.sends.iter().zip(&g.recvs) {
            compare(ctx, runs, s, r);
            matching.send_to_recv.insert(s, r);
        }
        let extra_sends = g.sends.iter().skip(g.recvs.len());
        let extra_recvs = g.recvs.iter().skip(g.sends.len());
        for &(ri, pos) in extra_sends.chain(extra_recvs) {
            let run = &runs[ri];
            let a = &run.acts[pos];
            let (other, verb) = if a.kind == ActionKindWire::TransferSend {
                ("transfer_receive", "from")
            } else {
                ("transfer_send", "to")
            };
            let what = format!(
                "no matching {other} of item {} {verb} robot {} in robot {}'s plan",
                a.item_name.unwrap_or("?"),
                run.id,
                a.partner_name.unwrap_or("?")
            );
            ctx.at(Rule::TransferMatch, run, a, what);
        }
    }
    matching
}

fn compare(ctx: &mut Ctx<'_>, runs: &[Run<'_>], s: At, r: At) {
    let (srun, send) = (&runs[s.0], &runs[s.0].acts[s.1]);
    let (rrun, recv) = (&runs[r.0], &runs[r.0].acts[r.1]);
    let partner = |x: &Act<'_>| format!("robot {}'s action {}", rrun.id, x.pos);
    let mut problems = Vec::new();
    // At a station the item may wait between the halves: the receive comes once the send is
    // done, any time after. Elsewhere the two happen together.
    let at_station = match (send.loc, recv.loc) {
        (super::resolve::Loc::Node(a), super::resolve::Loc::Node(b)) => {
            a == b && ctx.sc.stations.contains(&a)
        }
        _ => false,
    };
    if send.timed && recv.timed {
        if at_station {
            // A plan keeps the station's rule (the planner times it so); in an executed
            // history a hand-to-hand exchange there (both halves together, as anywhere else)
            // is what happened, and the simulator executes station hand-overs that way.
            let ready = send.time + send.dur;
            let hand_to_hand = ctx.history() && close(send.time, recv.time);
            if !super::geq(recv.time, ready) && !hand_to_hand {
                problems.push(format!(
                    "at station the receive ({}, time {}) comes before the send is done (time {} + duration {})",
                    partner(recv),
                    recv.time,
                    send.time,
                    send.dur
                ));
            }
        } else if !close(send.time, recv.time) {
            problems.push(format!(
                "time {} differs from {} ({})",
                send.time,
                recv.time,
                partner(recv)
            ));
        }
        if !close(send.dur, recv.dur) {
            problems.push(format!(
                "duration {} differs from {} ({})",
                send.dur,
                recv.dur,
                partner(recv)
            ));
        }
    }
    if send.loc != recv.loc {
        let name = |x: &Act<'_>| match x.loc {
            super::resolve::Loc::Node(n) => ctx.sc.map.name(n),
            _ => "an unknown or null location".into(),
        };
        problems.push(format!(
            "location {} differs from {} ({})",
            name(send),
            name(recv),
            partner(recv)
        ));
    }
    for p in problems {
        ctx.at(
            Rule::TransferMatch,
            srun,
            send,
            format!("send and receive must agree: {p}"),
        );
    }
}
