//! `baton example cobot-a | cobot-b`: the two CoBot examples of the paper's Section VI-A on an
//! office floor (`examples/cobot/`, built into the binary), each printing its comparison and,
//! with `--svg`, drawing every robot's timeline (see `timeline`).
//!
//! - **cobot-a** (Fig. 4): two robots; items 1 and 2 requested at 0 s, item 3 at 150 s, item 4 at
//!   200 s. The online MIP without transfers (the CoBots' original scheduler, re-solved at every
//!   request) against the online auction with transfers: distance driven and completion time.
//! - **cobot-b** (Fig. 5): three robots, five tasks requested together; the auction plans two
//!   hand-overs to the robot that then delivers three items; that robot is switched off at once,
//!   the planner finds it dead and re-plans, and the executed history is checked.
//!
//! Exit 0 when every history is valid and the example shows what it should (a: the auction
//! drives less; b: every item the dead robot did not hold is delivered), 1 when not.

use crate::files::{load_scenario, write_output};
use crate::mip::solves_line;
use crate::show::num;
use crate::timeline::{svg, Panel};
use crate::Outcome;
use anyhow::{anyhow, bail};
use baton::check::check_history;
use baton::format::plan::ActionKindWire as K;
use baton::format::{plan_file, read_scenario, PlanFile};
use baton::model::Scenario;
use baton::online::Event;
use baton::units::Time;
use baton_mip::{MipOptions, MipReplanner};
use baton_sim::faults::FaultSpec;
use baton_sim::sim::{simulate, simulate_with, snapshot_before, SimConfig, SimOutcome};
use clap::{Args, Subcommand};
use std::fmt::Write;
use std::path::PathBuf;
use std::sync::Arc;

/// The scenario of example (a), as shipped in `examples/cobot/`.
pub const COBOT_A: &str = include_str!("../../../examples/cobot/cobot-a.json");
/// The scenario of example (b).
pub const COBOT_B: &str = include_str!("../../../examples/cobot/cobot-b.json");

/// The examples.
#[derive(Debug, Subcommand)]
pub enum Example {
    /// Fig. 4: online MIP without transfers against the online auction with transfers.
    CobotA(ExampleArgs),
    /// Fig. 5: two planned transfers, then the robot due to deliver dies and tasks are re-planned.
    CobotB(ExampleArgs),
}

/// Arguments of each example.
#[derive(Debug, Args)]
pub struct ExampleArgs {
    /// Write the robots' timelines here as SVG.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
    /// Use this scenario instead of the built-in one (same robots and items expected).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Seconds per MIP solve (cobot-a).
    #[arg(long, value_name = "S", default_value_t = 60.0)]
    time_limit: f64,
}

/// Runs `baton example`.
pub fn run(e: Example) -> Outcome {
    match e {
        Example::CobotA(a) => {
            let sc = scenario(&a, COBOT_A)?;
            let (text, svg_doc, ok) = cobot_a(&sc, a.time_limit)?;
            finish(text, svg_doc, &a, ok)
        }
        Example::CobotB(a) => {
            let sc = scenario(&a, COBOT_B)?;
            let (text, svg_doc, ok) = cobot_b(&sc)?;
            finish(text, svg_doc, &a, ok)
        }
    }
}

fn scenario(a: &ExampleArgs, built_in: &str) -> anyhow::Result<Scenario> {
    match &a.scenario {
        Some(p) => load_scenario(p),
        None => read_scenario(built_in).map_err(|e| anyhow!("built-in example: {e:?}")),
    }
}

fn finish(text: String, doc: String, a: &ExampleArgs, ok: bool) -> Outcome {
    print!("{text}");
    if let Some(p) = &a.svg {
        write_output(Some(p), &doc, "timeline")?;
        println!("timeline written to {}", p.display());
    }
    Ok(crate::exit_code(ok))
}

/// When the last action of a history ends (its completion time).
pub fn completion(h: &PlanFile) -> f64 {
    h.robots
        .iter()
        .flat_map(|r| r.actions.iter())
        .filter(|a| !matches!(a.kind, K::Start | K::End | K::Visit))
        .map(|a| a.time + a.duration)
        .fold(0.0, f64::max)
}

fn clock(t: f64) -> String {
    let s = t.round() as i64;
    format!("{} min {:02} s", s / 60, s % 60)
}

/// Item releases after time 0, as timeline marks.
fn request_marks(sc: &Scenario) -> Vec<(f64, String)> {
    let mut v: Vec<(f64, String)> = Vec::new();
    for it in &sc.items {
        match v.iter_mut().find(|m| m.0 == it.release.0) {
            Some(m) => m.1.push_str(&format!(", {}", it.id)),
            None => v.push((it.release.0, format!("request {}", it.id))),
        }
    }
    v
}

/// What example (a) found, for the test and the report.
pub struct CobotA {
    /// The online MIP run.
    pub mip: SimOutcome,
    /// The online auction with transfers.
    pub auction: SimOutcome,
    /// The MIP's re-solves.
    pub solves: String,
}

/// Runs both planners on example (a).
pub fn run_cobot_a(sc: &Scenario, time_limit: f64) -> CobotA {
    let replanner = Arc::new(MipReplanner::new(MipOptions {
        time_limit: Some(time_limit),
        ..MipOptions::default()
    }));
    let cfg = SimConfig::default();
    let mip = simulate_with(sc, &cfg, Some(replanner.clone()));
    let auction = simulate(sc, &cfg);
    CobotA {
        mip,
        auction,
        solves: solves_line(&replanner.records()),
    }
}

fn cobot_a(sc: &Scenario, time_limit: f64) -> anyhow::Result<(String, String, bool)> {
    let r = run_cobot_a(sc, time_limit);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "cobot-a (Fig. 4): {} robots; requests: {}",
        sc.robots.len(),
        request_marks(sc)
            .iter()
            .map(|(at, l)| format!("{} at {} s", l.trim_start_matches("request "), num(*at)))
            .collect::<Vec<_>>()
            .join("; ")
    );
    let _ = writeln!(
        t,
        "{:<34}{:>12}{:>16}{:>11}{:>11}  history",
        "", "distance", "completion", "transfers", "delivered"
    );
    let mut ok = true;
    for (name, out) in [
        ("online MIP, no transfers", &r.mip),
        ("online auction, transfers", &r.auction),
    ] {
        let rep = check_history(sc, &out.history);
        ok &= rep.is_valid() && !out.timed_out;
        let s = &out.history.summary;
        let _ = writeln!(
            t,
            "{name:<34}{:>10} m{:>16}{:>11}{:>11}  {}",
            num(s.distance),
            clock(completion(&out.history)),
            s.transfers,
            s.delivered,
            if rep.is_valid() { "valid" } else { "INVALID" }
        );
    }
    let _ = writeln!(
        t,
        "{:<34}{:>12}{:>16}",
        "paper, MIP (its building)", "280.7 m", "5 min 45 s"
    );
    let _ = writeln!(
        t,
        "{:<34}{:>12}{:>16}",
        "paper, auction (its building)", "162.1 m", "4 min 00 s"
    );
    let _ = writeln!(t, "MIP: {}", r.solves);
    let (dm, da) = (
        r.mip.history.summary.distance,
        r.auction.history.summary.distance,
    );
    let less = da < dm;
    ok &= less;
    let _ = writeln!(
        t,
        "the auction with transfers drives {} m {} than the online MIP without ({:.0}% of it)",
        num((dm - da).abs()),
        if less { "less" } else { "MORE" },
        100.0 * da / dm
    );
    let marks = request_marks(sc);
    let doc = svg(
        "cobot-a: two robots, four requests (after Fig. 4)",
        &[
            Panel {
                title: format!(
                    "(a) online MIP without transfers: {} m, done at {}",
                    num(dm),
                    clock(completion(&r.mip.history))
                ),
                plan: &r.mip.history,
                marks: marks.clone(),
            },
            Panel {
                title: format!(
                    "(b) online auction with transfers: {} m, done at {}",
                    num(da),
                    clock(completion(&r.auction.history))
                ),
                plan: &r.auction.history,
                marks,
            },
        ],
    );
    Ok((t, doc, ok))
}

/// What example (b) found.
pub struct CobotB {
    /// The plan made at time 0 with every task known.
    pub planned: PlanFile,
    /// The robot that plan has deliver the most items (the one switched off).
    pub victim: usize,
    /// The run with that robot dead from `died_at` on.
    pub run: SimOutcome,
    /// When it was switched off.
    pub died_at: f64,
}

/// Plans example (b), picks the robot due to deliver the most, and runs it dead.
///
/// # Errors
/// When the scenario has no robot or no item.
pub fn run_cobot_b(sc: &Scenario) -> anyhow::Result<CobotB> {
    if sc.robots.is_empty() || sc.items.is_empty() {
        bail!("cobot-b needs robots and items");
    }
    // The plan the simulated run follows from time 0: the online planner's, after the five
    // requests (released together, answered one by one).
    let calm = SimConfig::default();
    let (mut planner, last) = snapshot_before(sc, &calm, sc.items.len() - 1)
        .ok_or_else(|| anyhow!("cobot-b: the run made fewer requests than there are items"))?;
    planner
        .request(last)
        .map_err(|e| anyhow!("cobot-b: the last request was refused: {e}"))?;
    let planned = plan_file(planner.scenario(), planner.schedule());
    let delivers = |r: usize| {
        planned.robots[r]
            .actions
            .iter()
            .filter(|a| a.kind == K::Deliver)
            .count()
    };
    let victim = (0..sc.robots.len())
        .max_by_key(|&r| (delivers(r), std::cmp::Reverse(r)))
        .unwrap_or(0);
    let died_at = 1.0;
    let cfg = SimConfig {
        faults: FaultSpec {
            deaths: vec![(victim, Time(died_at))],
            ..FaultSpec::default()
        },
        ..SimConfig::default()
    };
    let run = simulate(sc, &cfg);
    Ok(CobotB {
        planned,
        victim,
        run,
        died_at,
    })
}

fn route_text(p: &PlanFile) -> String {
    let mut t = String::new();
    for r in &p.robots {
        let steps: Vec<String> = r
            .actions
            .iter()
            .filter_map(|a| {
                let item = a.item.as_deref().unwrap_or("");
                let at = a.location.as_deref().unwrap_or("anywhere");
                let what = match a.kind {
                    K::Retrieve if a.carried => return None,
                    K::Retrieve => format!("retrieve {item}"),
                    K::Deliver => format!("deliver {item}"),
                    K::TransferSend => {
                        format!("send {item} to {}", a.partner.as_deref().unwrap_or("?"))
                    }
                    K::TransferReceive => {
                        format!(
                            "receive {item} from {}",
                            a.partner.as_deref().unwrap_or("?")
                        )
                    }
                    _ => return None,
                };
                Some(format!("{what} @{at} {}s", num(a.time.round())))
            })
            .collect();
        let died = r
            .died_at
            .map(|d| format!(" — died at {} s", num(d)))
            .unwrap_or_default();
        let _ = writeln!(
            t,
            "  {:<9} {}{died}",
            r.id,
            if steps.is_empty() {
                "(nothing)".to_string()
            } else {
                steps.join(", ")
            }
        );
    }
    t
}

fn cobot_b(sc: &Scenario) -> anyhow::Result<(String, String, bool)> {
    let b = run_cobot_b(sc)?;
    let victim_id = &sc.robots[b.victim].id;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "cobot-b (Fig. 5): {} robots, {} tasks requested together",
        sc.robots.len(),
        sc.items.len()
    );
    let _ = writeln!(
        t,
        "planned at 0 s by the online auction with transfers: {} m, {} transfers, done at {}",
        num(b.planned.summary.distance),
        b.planned.summary.transfers,
        clock(completion(&b.planned))
    );
    t.push_str(&route_text(&b.planned));
    let dead_seen = b.run.events.iter().find_map(|(at, e)| match e {
        Event::Dead { robot } if *robot == b.victim => Some(at.0),
        _ => None,
    });
    let _ = writeln!(
        t,
        "{victim_id} (due to deliver the most) switched off at {} s; found dead at {}",
        num(b.died_at),
        dead_seen.map_or("never".to_string(), |d| format!(
            "{} s, tasks re-planned",
            num(d)
        ))
    );
    let h = &b.run.history;
    let rep = check_history(sc, h);
    let _ = writeln!(
        t,
        "executed: {} m, {} transfers, {} delivered, {} lost (aboard {victim_id}), done at {}",
        num(h.summary.distance),
        h.summary.transfers,
        h.summary.delivered,
        h.lost.len(),
        clock(completion(h))
    );
    t.push_str(&route_text(h));
    let delivered: Vec<&str> = h
        .robots
        .iter()
        .flat_map(|r| r.actions.iter())
        .filter(|a| a.kind == K::Deliver)
        .filter_map(|a| a.item.as_deref())
        .collect();
    let missing: Vec<&str> = sc
        .items
        .iter()
        .map(|it| it.id.as_str())
        .filter(|id| !delivered.contains(id) && !h.lost.iter().any(|l| l == id))
        .collect();
    let ok = rep.is_valid() && missing.is_empty() && !b.run.timed_out;
    let _ = writeln!(
        t,
        "history {}; every task {victim_id} did not hold delivered: {}",
        if rep.is_valid() {
            "valid (checker)"
        } else {
            "INVALID"
        },
        if missing.is_empty() {
            "yes".to_string()
        } else {
            format!("NO, missing {}", missing.join(", "))
        }
    );
    if !rep.is_valid() {
        t.push_str(&rep.to_string());
    }
    let mut marks = vec![(b.died_at, format!("{victim_id} off"))];
    if let Some(d) = dead_seen {
        marks.push((d, "found dead: re-plan".to_string()));
    }
    let doc = svg(
        "cobot-b: three robots, five tasks, a robot dies (after Fig. 5)",
        &[
            Panel {
                title: format!(
                    "(a) planned with {} transfers: {} m",
                    b.planned.summary.transfers,
                    num(b.planned.summary.distance)
                ),
                plan: &b.planned,
                marks: Vec::new(),
            },
            Panel {
                title: format!(
                    "(b) executed after {victim_id} died: {} m, done at {}",
                    num(h.summary.distance),
                    clock(completion(h))
                ),
                plan: h,
                marks,
            },
        ],
    );
    Ok((t, doc, ok))
}
