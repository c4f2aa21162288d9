//! The ops a bridge (and an operator) uses beside reports: robots the server cannot hear
//! (`Op::Unreachable` / `Op::Reachable`), observations for the event log (`Op::Observe`), and
//! pausing a robot (`POST /api/v1/robots/{id}/pause` and `/resume`), with the simulated robots
//! obeying a pause.

mod common;

use baton::online::PlannerConfig;
use baton::units::Time;
use baton_fleet::fleet::{run_fleet, FleetOptions};
use baton_server::core::Core;
use baton_server::ops::{Op, ReportSpec, OBSERVATION_KINDS};
use baton_server::wire::EventView;
use common::{start, TestServer};
use serde_json::{json, Value};
use std::time::Duration;

fn standing(robot: &str, t: f64) -> ReportSpec {
    ReportSpec {
        robot: robot.into(),
        at: "dock".into(),
        moving: false,
        from: None,
        ready_at: t,
        done: Vec::new(),
        held: Vec::new(),
    }
}

fn robots(ids: &[&str]) -> Vec<String> {
    ids.iter().map(|s| s.to_string()).collect()
}

/// A core and the log it would have written (ops that changed nothing are not logged, as in
/// the engine).
struct Logged {
    core: Core,
    log: Vec<(f64, Op)>,
}

impl Logged {
    fn new() -> Logged {
        let cfg = PlannerConfig {
            dead_timeout: Time(10.0),
            delay_threshold: Time(5.0),
            ..PlannerConfig::default()
        };
        Logged {
            core: Core::new(baton_server::setup::demo_scenario(), cfg),
            log: Vec::new(),
        }
    }
    fn apply(&mut self, t: f64, op: Op) -> baton_server::core::Applied {
        let a = self
            .core
            .apply(t, &op)
            .unwrap_or_else(|e| panic!("{op:?}: {e}"));
        if a.changed {
            self.log.push((self.core.last_time(), op));
        }
        a
    }
    /// The others stand at the dock and report.
    fn others_report(&mut self, t: f64, except: &str) {
        let reports = ["bot-1", "bot-2", "bot-3", "bot-4"]
            .iter()
            .filter(|b| **b != except)
            .map(|b| standing(b, t))
            .collect();
        self.apply(t, Op::Report { reports });
    }
    fn alive(&self, id: &str) -> bool {
        self.core
            .planner()
            .is_alive(self.core.robot_index(id).unwrap())
    }
    fn view(&self, id: &str) -> Value {
        serde_json::to_value(self.core.robot_view(self.core.robot_index(id).unwrap())).unwrap()
    }
}

fn kinds(evs: &[EventView]) -> Vec<&str> {
    evs.iter().map(|e| e.kind.as_str()).collect()
}

#[test]
fn an_unreachable_robot_outlives_the_dead_timeout_and_is_judged_again_once_reachable() {
    let mut l = Logged::new();
    let a = l.apply(
        0.0,
        Op::Unreachable {
            robots: robots(&["bot-1"]),
        },
    );
    let ev = a.events.last().unwrap();
    assert_eq!(ev.kind, "robots_unreachable");
    assert_eq!(ev.detail.as_deref(), Some("bot-1"));
    assert_eq!(l.view("bot-1")["reachable"], false);
    assert_eq!(l.view("bot-2")["reachable"], true);
    // bot-1 says nothing for 25 s (the dead timeout is 10) through ticks; the others report.
    for t in [5.0, 15.0, 25.0] {
        l.others_report(t, "bot-1");
        l.apply(t + 0.5, Op::Tick);
    }
    assert!(l.alive("bot-1"), "an unreachable robot is not judged");
    assert_eq!(l.view("bot-1")["status"], "working");
    // Reachable again at 30: judged from 30 plus the clock tolerance (2 s) on.
    let a = l.apply(
        30.0,
        Op::Reachable {
            robots: robots(&["bot-1"]),
        },
    );
    assert_eq!(kinds(&a.events), ["robots_reachable"]);
    assert_eq!(l.view("bot-1")["reachable"], true);
    l.others_report(35.0, "bot-1");
    l.others_report(40.0, "bot-1");
    l.apply(41.0, Op::Tick);
    assert!(
        l.alive("bot-1"),
        "dead only a full timeout after it is reachable"
    );
    let a = l.apply(43.0, Op::Tick);
    assert!(kinds(&a.events).contains(&"robot_dead"), "{:?}", a.events);
    assert!(!l.alive("bot-1"));
    for b in ["bot-2", "bot-3", "bot-4"] {
        assert!(l.alive(b), "{b} reported");
    }

    // Replaying the log through a fresh core gives the same state.
    let mut replay = Logged::new();
    replay.core.set_replaying(true);
    for (t, op) in &l.log {
        replay.core.apply(*t, op).unwrap();
    }
    replay.core.set_replaying(false);
    for b in ["bot-1", "bot-2", "bot-3", "bot-4"] {
        assert_eq!(replay.view(b), l.view(b), "{b}");
    }
    assert_eq!(replay.core.events_after(0), l.core.events_after(0));
    assert_eq!(replay.core.schedule_view(43.0), l.core.schedule_view(43.0));
    assert_eq!(replay.core.stats(43.0), l.core.stats(43.0));
}

#[test]
fn unreachable_and_reachable_name_the_robot_that_does_not_exist() {
    let mut l = Logged::new();
    for op in [
        Op::Unreachable {
            robots: robots(&["bot-1", "nobody"]),
        },
        Op::Reachable {
            robots: robots(&["nobody"]),
        },
    ] {
        let e = l.core.apply(1.0, &op).unwrap_err();
        assert_eq!(e.status.as_u16(), 404);
        assert_eq!(e.code, "not_found");
        let field = if matches!(op, Op::Unreachable { .. }) {
            "robots[1]"
        } else {
            "robots[0]"
        };
        assert_eq!(e.field, field);
        assert!(e.message.contains("nobody"), "{}", e.message);
    }
    // Nothing changed.
    assert_eq!(l.core.ops_applied(), 0);
    assert_eq!(l.view("bot-1")["reachable"], true);
}

#[test]
fn a_resume_makes_every_robot_reachable() {
    let mut l = Logged::new();
    l.apply(
        0.0,
        Op::Unreachable {
            robots: robots(&["bot-1", "bot-2"]),
        },
    );
    l.apply(3.0, Op::Resume);
    assert_eq!(l.view("bot-1")["reachable"], true);
    assert_eq!(l.view("bot-2")["reachable"], true);
}

#[test]
fn an_observation_is_an_event_and_nothing_else() {
    let mut l = Logged::new();
    let before = l.core.schedule_view(1.0);
    let revisions = l.core.revisions();
    for (i, kind) in OBSERVATION_KINDS.iter().enumerate() {
        let a = l.apply(
            1.0 + i as f64,
            Op::Observe {
                robot: "bot-2".into(),
                kind: kind.to_string(),
                detail: format!("seen {i}"),
            },
        );
        assert_eq!(a.events.len(), 1, "{:?}", a.events);
        let ev = &a.events[0];
        assert_eq!(ev.kind, *kind);
        assert_eq!(ev.robot.as_deref(), Some("bot-2"));
        assert_eq!(ev.detail, Some(format!("seen {i}")));
        assert!(a.revisions.is_empty());
    }
    assert_eq!(l.log.len(), OBSERVATION_KINDS.len(), "each logged");
    let mut after = l.core.schedule_view(1.0);
    after.last_event = before.last_event;
    assert_eq!(after, before, "no plan changed");
    assert_eq!(l.core.revisions(), revisions);
    // An empty detail is none; a long one is cut short.
    let a = l.apply(
        20.0,
        Op::Observe {
            robot: "bot-1".into(),
            kind: "robot_error_cleared".into(),
            detail: String::new(),
        },
    );
    assert_eq!(a.events[0].detail, None);
    let a = l.apply(
        21.0,
        Op::Observe {
            robot: "bot-1".into(),
            kind: "robot_error".into(),
            detail: "é".repeat(5000),
        },
    );
    let d = a.events[0].detail.clone().unwrap();
    assert_eq!(d.chars().count(), 1000);
    assert!(d.ends_with('…'));
    // An unknown kind names `kind`; an unknown robot `robot`; nothing is logged.
    let n = l.core.ops_applied();
    let e = l
        .core
        .apply(
            22.0,
            &Op::Observe {
                robot: "bot-1".into(),
                kind: "robot_exploded".into(),
                detail: String::new(),
            },
        )
        .unwrap_err();
    assert_eq!(
        (e.status.as_u16(), e.code, e.field.as_str()),
        (422, "invalid_value", "kind")
    );
    assert!(e.message.contains("load_mismatch"), "{}", e.message);
    let e = l
        .core
        .apply(
            22.0,
            &Op::Observe {
                robot: "bot-9".into(),
                kind: "robot_error".into(),
                detail: String::new(),
            },
        )
        .unwrap_err();
    assert_eq!((e.status.as_u16(), e.field.as_str()), (404, "robot"));
    assert_eq!(l.core.ops_applied(), n);
}

async fn events(s: &TestServer) -> Vec<Value> {
    s.engine
        .call(|ctx| ctx.core.events_after(0))
        .await
        .unwrap()
        .into_iter()
        .map(|e| serde_json::to_value(e).unwrap())
        .collect()
}

#[tokio::test]
async fn the_bridge_ops_run_through_the_engine_are_logged_and_replayed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().to_path_buf();
    let s = common::serve(dir, common::office(&path, 0.0)).await;
    // Nobody reports; bot-1 and bot-2 go out of reach at 10.
    s.engine.clock.set(10.0);
    s.engine
        .run(|ctx| {
            ctx.apply(Op::Unreachable {
                robots: robots(&["bot-1", "bot-2"]),
            })
            .map(|_| ())
        })
        .await
        .unwrap();
    let r = s.get("/api/v1/robots/bot-1", &s.operator).await.body;
    assert_eq!(r["reachable"], false, "{r}");
    // A refusal is the API's error, naming the field.
    let e = s
        .engine
        .run(|ctx| {
            ctx.apply(Op::Reachable {
                robots: robots(&["bot-1", "bot-7"]),
            })
            .map(|_| ())
        })
        .await
        .unwrap_err();
    assert_eq!((e.status.as_u16(), e.field.as_str()), (404, "robots[1]"));
    // Past the dead timeout (60): the two out of reach live, the others die.
    s.engine.clock.set(100.0);
    s.engine.tick().await.unwrap();
    let list = s.get("/api/v1/robots", &s.operator).await.body;
    let status = |list: &Value, id: &str| {
        list["robots"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["id"] == id)
            .unwrap()["status"]
            .clone()
    };
    assert_eq!(status(&list, "bot-1"), "working");
    assert_eq!(status(&list, "bot-2"), "working");
    assert_eq!(status(&list, "bot-3"), "dead");
    // bot-1 is heard again at 110: dead at 173 (60 and the clock tolerance of 2 after 110).
    s.engine.clock.set(110.0);
    s.engine
        .run(|ctx| {
            ctx.apply(Op::Reachable {
                robots: robots(&["bot-1"]),
            })
            .map(|_| ())
        })
        .await
        .unwrap();
    s.engine
        .run(|ctx| {
            ctx.apply(Op::Observe {
                robot: "bot-1".into(),
                kind: "connection_online".into(),
                detail: "the robot's MQTT connection is ONLINE".into(),
            })
            .map(|_| ())
        })
        .await
        .unwrap();
    s.engine.clock.set(171.0);
    s.engine.tick().await.unwrap();
    let list = s.get("/api/v1/robots", &s.operator).await.body;
    assert_eq!(status(&list, "bot-1"), "working");
    s.engine.clock.set(173.0);
    s.engine.tick().await.unwrap();
    let list = s.get("/api/v1/robots", &s.operator).await.body;
    assert_eq!(status(&list, "bot-1"), "dead");
    assert_eq!(status(&list, "bot-2"), "working");
    let evs = events(&s).await;
    let find = |kind: &str| {
        evs.iter()
            .find(|e| e["kind"] == kind)
            .unwrap_or_else(|| panic!("no {kind} in {evs:?}"))
            .clone()
    };
    assert_eq!(find("robots_unreachable")["detail"], "bot-1, bot-2");
    assert_eq!(find("robots_reachable")["detail"], "bot-1");
    let seen = find("connection_online");
    assert_eq!(seen["robot"], "bot-1");
    assert_eq!(seen["detail"], "the robot's MQTT connection is ONLINE");

    // A restart replays the log to the same robots and events; its resume makes bot-2
    // reachable again (the bridge says again what it cannot hear once it is back).
    let robots_before = list;
    let operator = s.operator.clone();
    let dir = s.stop_keeping_dir().await;
    let mut s2 = common::serve(dir, common::office(&path, 0.0)).await;
    s2.operator = operator;
    assert_eq!(events(&s2).await, evs);
    let mut list = s2.get("/api/v1/robots", &s2.operator).await.body;
    assert_eq!(list["robots"][1]["reachable"], true);
    list["robots"][1]["reachable"] = json!(false);
    assert_eq!(list, robots_before);
    s2.shutdown().await;
}

#[tokio::test]
async fn an_operator_pauses_and_resumes_a_robot() {
    let s = start(0.0).await;
    let token = s.robot_token("bot-1");
    let plan = s.get("/api/v1/robots/bot-1/plan", &token).await.body;
    assert_eq!(plan["paused"], false);
    let rev = plan["revision"].as_u64().unwrap();
    // Only the operator.
    let ann = s.person("ann").await;
    let r = s.post("/api/v1/robots/bot-1/pause", &ann, json!({})).await;
    assert_eq!(r.status, 403);
    let r = s
        .post("/api/v1/robots/bot-1/pause", &token, json!({}))
        .await;
    assert_eq!(r.status, 403);
    let r = s
        .post("/api/v1/robots/bot-1/pause", &s.operator, json!({}))
        .await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    assert_eq!(r.body["id"], "bot-1");
    assert_eq!(r.body["paused"], true);
    assert_eq!(r.body["status"], "working");
    // The robot sees it in its plan, as a new revision (a long-poll wakes).
    let plan = s
        .get(
            &format!("/api/v1/robots/bot-1/plan?after={rev}&wait=1"),
            &token,
        )
        .await
        .body;
    assert_eq!(plan["paused"], true, "{plan}");
    assert!(plan["revision"].as_u64().unwrap() > rev);
    let sched = s.get("/api/v1/schedule", &s.operator).await.body;
    assert_eq!(sched["plans"][0]["paused"], true);
    assert_eq!(sched["plans"][1]["paused"], false);
    let r = s.get("/api/v1/robots/bot-1", &s.operator).await.body;
    assert_eq!(r["paused"], true);
    // Twice is a conflict; so is resuming a robot that is not paused.
    let r = s
        .post("/api/v1/robots/bot-1/pause", &s.operator, json!({}))
        .await;
    assert_eq!((r.status, r.body["code"].as_str()), (409, Some("conflict")));
    let r = s
        .post("/api/v1/robots/bot-2/resume", &s.operator, json!({}))
        .await;
    assert_eq!((r.status, r.body["code"].as_str()), (409, Some("conflict")));
    let r = s
        .post("/api/v1/robots/bot-9/pause", &s.operator, json!({}))
        .await;
    assert_eq!(r.status, 404);
    // Resume.
    let r = s
        .post("/api/v1/robots/bot-1/resume", &s.operator, json!({}))
        .await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    assert_eq!(r.body["paused"], false);
    let plan = s.get("/api/v1/robots/bot-1/plan", &token).await.body;
    assert_eq!(plan["paused"], false);
    let evs = events(&s).await;
    let ours: Vec<&str> = evs
        .iter()
        .filter(|e| e["robot"] == "bot-1" && e["kind"] != "plan_revised")
        .map(|e| e["kind"].as_str().unwrap())
        .collect();
    assert_eq!(ours, ["robot_paused", "robot_resumed"]);
    // A dead or decommissioned robot cannot be paused, and says why.
    s.post("/api/v1/robots/bot-3/dead", &s.operator, json!({}))
        .await;
    let r = s
        .post("/api/v1/robots/bot-3/pause", &s.operator, json!({}))
        .await;
    assert_eq!(r.status, 409);
    assert!(
        r.body["message"].as_str().unwrap().contains("is dead"),
        "{:?}",
        r.body
    );
    s.post("/api/v1/robots/bot-4/decommission", &s.operator, json!({}))
        .await;
    let r = s
        .post("/api/v1/robots/bot-4/pause", &s.operator, json!({}))
        .await;
    assert_eq!(r.status, 409);
    assert!(
        r.body["message"]
            .as_str()
            .unwrap()
            .contains("is decommissioned"),
        "{:?}",
        r.body
    );
    s.shutdown().await;
}

const SPEEDUP: f64 = 20.0;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_simulated_robot_waits_while_paused_and_carries_on_when_resumed() {
    let s = start(SPEEDUP).await;
    // bot-1 is the only robot taking work.
    for b in ["bot-2", "bot-3", "bot-4"] {
        let r = s
            .post(
                &format!("/api/v1/robots/{b}/decommission"),
                &s.operator,
                json!({}),
            )
            .await;
        assert_eq!(r.status, 200);
    }
    let (stop, rx) = tokio::sync::watch::channel(false);
    let opts = FleetOptions {
        server: s.base.clone(),
        robots: s.robots.clone(),
        faults: Vec::new(),
        heartbeat: None,
        report_hops: true,
    };
    let fleet = tokio::spawn(run_fleet(opts, rx));
    tokio::time::sleep(Duration::from_millis(300)).await;
    let ann = s.person("ann").await;
    let r = s
        .post(
            "/api/v1/requests",
            &ann,
            json!({"pickup": "kitchen", "dropoff": "R204", "window": "soft"}),
        )
        .await;
    assert_eq!(r.status, 201, "{:?}", r.body);
    assert_eq!(r.body["robots"], json!(["bot-1"]));
    let id = r.body["id"].as_str().unwrap().to_string();
    let r = s
        .post("/api/v1/robots/bot-1/pause", &s.operator, json!({}))
        .await;
    assert_eq!(r.status, 200);
    let paused_at = s.get("/api/v1/clock", "").await.body["now"]
        .as_f64()
        .unwrap();
    // 70 server seconds paused (the dock is 34 s from the kitchen): longer than the delay
    // threshold (30) and the dead timeout (60).
    tokio::time::sleep(Duration::from_secs_f64(70.0 / SPEEDUP)).await;
    let q = s.get(&format!("/api/v1/requests/{id}"), &ann).await.body;
    assert_eq!(q["status"], "planned", "picked up while paused: {q}");
    let bot = s.get("/api/v1/robots/bot-1", &s.operator).await.body;
    assert_eq!(bot["status"], "working", "it kept reporting: {bot}");
    assert!(
        bot["last_heard"].as_f64().unwrap() > paused_at + 30.0,
        "heartbeats while paused: {bot}"
    );
    let evs = events(&s).await;
    assert!(
        !evs.iter()
            .any(|e| e["kind"] == "item_picked_up" && e["item"] == id.as_str()),
        "{evs:?}"
    );
    // Resumed: it fetches and delivers the item.
    let r = s
        .post("/api/v1/robots/bot-1/resume", &s.operator, json!({}))
        .await;
    assert_eq!(r.status, 200);
    let end = std::time::Instant::now() + Duration::from_secs(60);
    loop {
        let q = s.get(&format!("/api/v1/requests/{id}"), &ann).await.body;
        if q["status"] == "delivered" {
            break;
        }
        assert!(std::time::Instant::now() < end, "not delivered: {q}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let _ = stop.send(true);
    let _ = fleet.await;
    s.shutdown().await;
}
