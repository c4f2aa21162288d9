//! A fuzz test of the API's inputs: seeded mutations of valid bodies (requests, robot
//! registrations, new people, robot state reports, edges) and query strings, sent to an
//! in-process server on loopback for `BATON_FUZZ_SECONDS` (default 30; the longer run is
//! `BATON_FUZZ_SECONDS=600 cargo test --release -p baton-server --test fuzz_api`, with
//! `BATON_FUZZ_SEED` to replay a seed).
//!
//! Every answer must come within 5 s (the bound), be a 2xx or a 4xx, and a 4xx must be
//! the JSON `{code, field, message}` with a code declared in `error::code`, a message, and a
//! field wherever a field is at fault. Afterwards the server still answers, its counts add up
//! (every request it answered is listed once, accepted or rejected), and the executed history
//! passes the checker.

mod common;

use baton_server::ratelimit::{RateLimiter, RateLimits};
use baton_server::{Options, Server};
use common::{Resp, TestServer};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::{json, Value};
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// The bound on one call.
const CALL_BOUND: Duration = Duration::from_secs(5);

/// Most accepted requests left standing at once (more are cancelled).
const MAX_LIVE: usize = 40;

/// Codes that always concern a field: their `field` is never empty.
const FIELD_CODES: [&str; 7] = [
    "unknown_field",
    "missing_field",
    "duplicate_field",
    "invalid_value",
    "unknown_node",
    "inverted_window",
    "past_window",
];

/// Every code declared in `error::code`, read from its source so the list cannot drift.
fn known_codes() -> Vec<String> {
    include_str!("../src/error.rs")
        .lines()
        .filter_map(|l| {
            let l = l.trim();
            let rest = l.strip_prefix("pub const ")?;
            let (_, value) = rest.split_once(": &str = \"")?;
            Some(value.trim_end_matches("\";").to_string())
        })
        .collect()
}

/// The office server without rate limits (the fuzz calls far faster than any client may).
async fn serve_unlimited() -> TestServer {
    let dir = tempfile::tempdir().unwrap();
    let o: Options = common::office(dir.path(), 0.0);
    let server = Server::open(o).unwrap();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    let (stop, mut rx) = watch::channel(false);
    let off = RateLimits {
        robot: None,
        person: None,
        operator: None,
        anonymous: None,
    };
    let limiter = RateLimiter::new(off, server.engine.creds.clone());
    let app = baton_server::api::app_with(server.engine.clone(), limiter);
    let task = tokio::spawn(baton_server::run(listener, app, async move {
        let _ = rx.changed().await;
    }));
    let robots = server
        .secrets
        .robots
        .iter()
        .map(|(id, token)| baton_fleet::fleet::SimRobot {
            id: id.clone(),
            token: token.clone(),
        })
        .collect();
    TestServer {
        base,
        operator: server.secrets.operator.clone().unwrap_or_default(),
        robots,
        engine: server.engine.clone(),
        client: reqwest::Client::new(),
        stop,
        dir,
        task,
    }
}

const NODES: [&str; 10] = [
    "R101", "R102", "R204", "mailroom", "kitchen", "lab", "dock", "cx", "cs0", "printer",
];

/// Values that break types, ranges and text rules.
fn odd_value(rng: &mut StdRng) -> Value {
    let long = "x".repeat(rng.gen_range(60..3000));
    let deep = (0..rng.gen_range(2..200)).fold(json!(1), |v, _| json!([v]));
    let picks = [
        json!(0),
        json!(-1),
        json!(1.5),
        json!(1e300),
        json!(-1e300),
        json!(1e12),
        json!(4_294_967_296u64),
        json!(u64::MAX),
        json!(""),
        json!(" "),
        json!(".."),
        json!("bot-1 "),
        json!("<b>x</b>"),
        json!("a\u{0}b"),
        json!("\u{1b}[31mred"),
        json!("a\u{200b}b"),
        json!("a\u{202e}b"),
        json!(long),
        Value::Null,
        json!(true),
        json!([]),
        json!({}),
        json!([1, "a"]),
        json!({"a": 1}),
        deep,
        json!(NODES[rng.gen_range(0..NODES.len())]),
        json!("m1"),
        json!(rng.gen_range(-10.0..10_000.0)),
    ];
    picks[rng.gen_range(0..picks.len())].clone()
}

/// Every path of a JSON tree, as keys and indices.
fn paths(v: &Value, at: &mut Vec<Vec<PathStep>>, here: &mut Vec<PathStep>) {
    at.push(here.clone());
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                here.push(PathStep::Key(k.clone()));
                paths(x, at, here);
                here.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate().take(8) {
                here.push(PathStep::Index(i));
                paths(x, at, here);
                here.pop();
            }
        }
        _ => {}
    }
}

#[derive(Clone, Debug)]
enum PathStep {
    Key(String),
    Index(usize),
}

fn at_mut<'a>(v: &'a mut Value, path: &[PathStep]) -> Option<&'a mut Value> {
    let mut cur = v;
    for s in path {
        cur = match s {
            PathStep::Key(k) => cur.get_mut(k)?,
            PathStep::Index(i) => cur.get_mut(*i)?,
        };
    }
    Some(cur)
}

/// One structural mutation: a value replaced, a key removed or added, a value wrapped.
fn mutate_tree(v: &mut Value, rng: &mut StdRng) {
    let mut all = Vec::new();
    paths(v, &mut all, &mut Vec::new());
    let path = all[rng.gen_range(0..all.len())].clone();
    let odd = odd_value(rng);
    match rng.gen_range(0..4) {
        0 | 1 => {
            if let Some(x) = at_mut(v, &path) {
                *x = odd;
            }
        }
        2 => {
            if let (Some(PathStep::Key(k)), Some(parent)) = (
                path.last(),
                at_mut(v, &path[..path.len().saturating_sub(1)]),
            ) {
                if let Some(m) = parent.as_object_mut() {
                    m.remove(k);
                }
            }
        }
        _ => {
            if let Some(Value::Object(m)) = at_mut(v, &path) {
                let key = ["colour", "id", "node", "time", "", "pickup"][rng.gen_range(0..6)];
                m.insert(key.to_string(), odd);
            } else if let Some(x) = at_mut(v, &path) {
                *x = json!([x.clone()]);
            }
        }
    }
}

/// Text-level damage: tokens inserted (NaN, numbers too large for any type, a key twice,
/// invalid UTF-8), a slice cut or repeated, the end cut off.
fn mutate_bytes(b: &mut Vec<u8>, rng: &mut StdRng) {
    let tokens: [&[u8]; 14] = [
        b",",
        b"{",
        b"}",
        b"]",
        b"\"",
        b":",
        b"NaN",
        b"1e400",
        b"-Infinity",
        b"18446744073709551616",
        b"\\ud800",
        b"\xff\xfe",
        b"\xc3\x28",
        b" \"pickup\": \"R101\", \"node\": \"dock\", ",
    ];
    let at = rng.gen_range(0..=b.len());
    match rng.gen_range(0..5) {
        0 | 1 => {
            let t = tokens[rng.gen_range(0..tokens.len())];
            b.splice(at..at, t.iter().copied());
        }
        2 => {
            let end = (at + rng.gen_range(1..8)).min(b.len());
            b.drain(at..end);
        }
        3 => {
            let end = (at + rng.gen_range(1..16)).min(b.len());
            let slice = b[at..end].to_vec();
            b.splice(at..at, slice);
        }
        _ => b.truncate(at),
    }
}

/// A valid body for a target, with random valid values.
fn seed_body(target: Target, rng: &mut StdRng, plan_ids: &[u64]) -> Value {
    let node = |rng: &mut StdRng| NODES[rng.gen_range(0..NODES.len())];
    match target {
        Target::Request => {
            let mut b = json!({"pickup": node(rng), "dropoff": node(rng),
                "window": if rng.gen_bool(0.5) { "soft" } else { "hard" }});
            if rng.gen_bool(0.5) {
                b["latest"] = json!(rng.gen_range(0.0..2000.0));
            }
            if rng.gen_bool(0.3) {
                b["earliest"] = json!(rng.gen_range(0.0..500.0));
            }
            if rng.gen_bool(0.3) {
                b["size"] = json!(rng.gen_range(1..3));
            }
            b
        }
        Target::Robot => json!({"id": format!("fz-{}", rng.gen_range(0..1000)),
            "start": node(rng), "capacity": rng.gen_range(1..4),
            "speed": rng.gen_range(0.1..3.0), "budget": rng.gen_range(0.0..20.0)}),
        Target::Person => json!({"name": format!("Person {}", rng.gen_range(0..1000))}),
        Target::Report => {
            let mut b = if rng.gen_bool(0.7) {
                json!({"node": node(rng)})
            } else {
                json!({"position": {"node": "dock", "next": "cx", "arrival": rng.gen_range(0.0..100.0)}})
            };
            if !plan_ids.is_empty() && rng.gen_bool(0.5) {
                let id = plan_ids[rng.gen_range(0..plan_ids.len())];
                b["done"] = json!([{"action": id}]);
            }
            if rng.gen_bool(0.3) {
                b["busy_until"] = json!(rng.gen_range(0.0..100.0));
            }
            b
        }
        Target::Edge => json!({"from": "cs0", "to": "cs1"}),
        _ => Value::Null,
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Target {
    Request,
    Robot,
    Person,
    Report,
    Edge,
    PlanQuery,
    ListQuery,
    Cancel,
}

/// A query string: valid pairs, some mutated; `wait` only ever small or invalid, so no
/// long-poll outlasts the bound.
fn seed_query(target: Target, rng: &mut StdRng) -> String {
    let odd = [
        "abc",
        "-1",
        "1e400",
        "NaN",
        "inf",
        "",
        "%zz",
        "%ff%fe",
        "18446744073709551616",
        "1.5",
        "live,planned",
        "teleported",
        "%E2%80%8B",
    ];
    let mut pairs: Vec<(String, String)> = match target {
        Target::PlanQuery => vec![
            ("after".into(), rng.gen_range(0..20).to_string()),
            (
                "wait".into(),
                ["0", "0.1", "-1", "NaN", "abc", "inf"][rng.gen_range(0..6)].into(),
            ),
        ],
        _ => vec![(
            "status".into(),
            ["planned", "live", "rejected,delivered", "lost"][rng.gen_range(0..4)].into(),
        )],
    };
    for _ in 0..rng.gen_range(0..3) {
        match rng.gen_range(0..3) {
            0 => {
                let i = rng.gen_range(0..pairs.len());
                if pairs[i].0 != "wait" {
                    pairs[i].1 = odd[rng.gen_range(0..odd.len())].into();
                }
            }
            1 => {
                let p = pairs[rng.gen_range(0..pairs.len())].clone();
                pairs.push(p);
            }
            _ => pairs.push(("x%00".into(), odd[rng.gen_range(0..odd.len())].into())),
        }
    }
    pairs
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join("&")
}

/// Ids for paths: valid, absent, or outside the grammar (percent-encoded).
fn path_id(rng: &mut StdRng) -> String {
    let ids = [
        "m1",
        "m2",
        "m9999",
        "bot-1",
        "bot-2",
        "a%20b",
        "%E2%80%8B",
        "m1%00",
        "%3Cb%3E",
        "x.y",
        "...",
        "-",
    ];
    ids[rng.gen_range(0..ids.len())].to_string()
}

/// Whether an answer keeps the rules; `Err` says what broke.
fn judge(r: &Resp, elapsed: Duration, body: &[u8], codes: &[String]) -> Result<(), String> {
    if elapsed > CALL_BOUND {
        return Err(format!("took {elapsed:?}"));
    }
    if !(200..300).contains(&r.status) && !(400..500).contains(&r.status) {
        return Err(format!("status {}", r.status));
    }
    if r.status < 400 {
        return Ok(());
    }
    let code = r.body["code"].as_str().ok_or("no code")?;
    let field = r.body["field"].as_str().ok_or("no field")?;
    let message = r.body["message"].as_str().ok_or("no message")?;
    if !codes.iter().any(|c| c == code) {
        return Err(format!("unknown code {code:?}"));
    }
    if message.is_empty() {
        return Err("empty message".into());
    }
    // A body that is not a JSON object is at fault as a whole (field ""), when parsing says
    // so; a query string or path has no body.
    let whole_body_at_fault = !body.is_empty()
        && !serde_json::from_slice::<Value>(body).is_ok_and(|v| v.is_object())
        && matches!(code, "invalid_value" | "wrong_type" | "malformed_json");
    let needs_field = !whole_body_at_fault && (FIELD_CODES.contains(&code) || code == "wrong_type");
    if needs_field && field.is_empty() {
        return Err(format!("{code} without a field"));
    }
    Ok(())
}

/// Counts the run keeps to check the server's own.
#[derive(Default, Debug)]
struct Tally {
    calls: u64,
    refused: u64,
    requests: u64,
    robots: u64,
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mutated_api_inputs_are_answered_in_time_with_known_json_errors() {
    let secs: f64 = std::env::var("BATON_FUZZ_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(30.0);
    let seed: u64 = std::env::var("BATON_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x0ba7_0018);
    println!("fuzz_api: seed {seed}, {secs} s");
    let mut rng = StdRng::seed_from_u64(seed);
    let s = serve_unlimited().await;
    let codes = known_codes();
    assert!(codes.len() > 20 && codes.iter().any(|c| c == "wrong_type"));
    let person = s.person("fuzz").await;
    let bot = s.robot_token("bot-1");
    let mut tally = Tally::default();
    let mut now = 0.0;
    let mut plan_ids: Vec<u64> = Vec::new();
    let mut live: std::collections::VecDeque<String> = Default::default();
    let end = Instant::now() + Duration::from_secs_f64(secs);
    while Instant::now() < end {
        // Inputs are under test here, not the planner's scale (bench/load.sh is): accepted
        // requests beyond MAX_LIVE are cancelled, oldest first, as a person would.
        while live.len() > MAX_LIVE {
            let id = live.pop_front().unwrap_or_default();
            let t0 = Instant::now();
            let r = s.delete(&format!("/api/v1/requests/{id}"), &person).await;
            if let Err(why) = judge(&r, t0.elapsed(), b"", &codes) {
                panic!(
                    "seed {seed}: cancelling {id}: {why}; answer {} {}",
                    r.status, r.body
                );
            }
        }
        if rng.gen_bool(0.05) {
            now += rng.gen_range(0.0..3.0);
            s.engine.clock.set(now);
        }
        if rng.gen_bool(0.02) {
            let p = s.get("/api/v1/robots/bot-1/plan", &bot).await;
            plan_ids = p.body["actions"]
                .as_array()
                .map(|a| a.iter().filter_map(|x| x["id"].as_u64()).collect())
                .unwrap_or_default();
        }
        let targets = [
            Target::Request,
            Target::Request,
            Target::Robot,
            Target::Person,
            Target::Report,
            Target::Report,
            Target::Edge,
            Target::PlanQuery,
            Target::ListQuery,
            Target::Cancel,
        ];
        let target = targets[rng.gen_range(0..targets.len())];
        let (method, path, token, body) = match target {
            Target::PlanQuery | Target::ListQuery => {
                let q = seed_query(target, &mut rng);
                let (path, token) = if target == Target::PlanQuery {
                    (format!("/api/v1/robots/bot-1/plan?{q}"), bot.clone())
                } else {
                    (format!("/api/v1/requests?{q}"), person.clone())
                };
                (reqwest::Method::GET, path, token, Vec::new())
            }
            Target::Cancel => {
                let m = if rng.gen_bool(0.5) {
                    reqwest::Method::DELETE
                } else {
                    reqwest::Method::GET
                };
                let path = format!("/api/v1/requests/{}", path_id(&mut rng));
                (m, path, person.clone(), Vec::new())
            }
            _ => {
                let mut v = seed_body(target, &mut rng, &plan_ids);
                for _ in 0..rng.gen_range(0..3) {
                    mutate_tree(&mut v, &mut rng);
                }
                let mut b = serde_json::to_vec(&v).unwrap();
                if rng.gen_bool(0.3) {
                    for _ in 0..rng.gen_range(1..4) {
                        mutate_bytes(&mut b, &mut rng);
                    }
                }
                let (m, path, token) = match target {
                    Target::Request => (
                        reqwest::Method::POST,
                        "/api/v1/requests".to_string(),
                        person.clone(),
                    ),
                    Target::Robot => (
                        reqwest::Method::POST,
                        "/api/v1/robots".to_string(),
                        s.operator.clone(),
                    ),
                    Target::Person => (
                        reqwest::Method::POST,
                        "/api/v1/people".to_string(),
                        s.operator.clone(),
                    ),
                    Target::Edge => {
                        let which = if rng.gen_bool(0.5) { "block" } else { "reopen" };
                        (
                            reqwest::Method::POST,
                            format!("/api/v1/map/edges/{which}"),
                            s.operator.clone(),
                        )
                    }
                    _ => {
                        let id = if rng.gen_bool(0.9) {
                            "bot-1".to_string()
                        } else {
                            path_id(&mut rng)
                        };
                        (
                            reqwest::Method::PUT,
                            format!("/api/v1/robots/{id}/state"),
                            bot.clone(),
                        )
                    }
                };
                (m, path, token, b)
            }
        };
        let mut req = s
            .client
            .request(method.clone(), s.url(&path))
            .bearer_auth(&token)
            .header("content-type", "application/json")
            .body(body.clone());
        if target == Target::Request && rng.gen_bool(0.3) {
            req = req.header("Idempotency-Key", format!("k{}", rng.gen_range(0..20)));
        }
        let t0 = Instant::now();
        let r =
            tokio::time::timeout(CALL_BOUND * 2, s.send(req))
                .await
                .unwrap_or_else(|_| {
                    panic!(
                    "seed {seed}, call {}: no answer within {:?}: {method} {path} {}; {tally:?}",
                    tally.calls,
                    CALL_BOUND * 2,
                    String::from_utf8_lossy(&body).chars().take(300).collect::<String>(),
                )
                });
        let elapsed = t0.elapsed();
        if let Err(why) = judge(&r, elapsed, &body, &codes) {
            panic!(
                "seed {seed}, call {}: {method} {path} {}: {why}; answer {} {}",
                tally.calls,
                String::from_utf8_lossy(&body)
                    .chars()
                    .take(300)
                    .collect::<String>(),
                r.status,
                r.body
            );
        }
        tally.calls += 1;
        tally.refused += u64::from(r.status >= 400);
        if target == Target::Request && r.status < 300 && !r.replayed {
            tally.requests += 1;
            if r.status == 201 {
                live.extend(r.body["id"].as_str().map(str::to_string));
            }
        }
        if target == Target::Robot && r.status == 201 {
            tally.robots += 1;
        }
    }
    println!("fuzz_api: {tally:?}");
    assert!(tally.calls > 100, "too few calls: {tally:?}");
    assert!(
        tally.refused > 0 && tally.refused < tally.calls,
        "{tally:?}"
    );

    // The server still answers, and its counts add up.
    let h = s.send(s.client.get(s.url("/healthz"))).await;
    assert_eq!(h.status, 200);
    let stats = s.stats().await;
    assert_eq!(stats["requests"].as_u64(), Some(tally.requests), "{stats}");
    assert_eq!(
        stats["accepted"].as_u64().unwrap() + stats["rejected"].as_u64().unwrap(),
        tally.requests,
        "{stats}"
    );
    let list = s.get("/api/v1/requests", &s.operator).await;
    assert_eq!(list.status, 200);
    assert_eq!(
        list.body["requests"].as_array().unwrap().len() as u64,
        tally.requests
    );
    let sched = s.get("/api/v1/schedule", &s.operator).await;
    assert_eq!(sched.status, 200);
    let fleet = 4 + tally.robots as usize;
    assert_eq!(sched.body["plans"].as_array().unwrap().len(), fleet);
    let robots = s.get("/api/v1/robots", &s.operator).await;
    assert_eq!(robots.body["robots"].as_array().unwrap().len(), fleet);
    // The executed history is valid; requests still under way (planned, aboard, returning)
    // are the only ones it may leave unaccounted for, or still aboard when the history ends
    // (a Route violation of no action: the end-of-run custody, not a broken chain).
    let unsettled: Vec<String> = list.body["requests"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| {
            ["planned", "picked_up", "returning"].contains(&r["status"].as_str().unwrap_or(""))
        })
        .filter_map(|r| r["id"].as_str().map(str::to_string))
        .collect();
    // A known gap of `baton-plan/1` (docs/server.md, "The executed history"): it cannot say
    // that a dead robot came back, so the items a robot held when it was declared dead read
    // as lost with no death once it rejoins. Those items (lost, aboard a robot that is alive
    // now), and only those, are left out.
    let robots_now = s.get("/api/v1/robots", &s.operator).await.body;
    let alive: Vec<String> = robots_now["robots"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["status"] != "dead")
        .filter_map(|r| r["id"].as_str().map(str::to_string))
        .collect();
    let lost_aboard = |r: &&Value| {
        let why = r["reason"].as_str().unwrap_or("");
        r["status"] == "lost" && alive.iter().any(|b| why.contains(&format!("robot {b} ")))
    };
    let lost_by_returner: Vec<String> = list.body["requests"]
        .as_array()
        .unwrap()
        .iter()
        .filter(lost_aboard)
        .filter_map(|r| r["id"].as_str().map(str::to_string))
        .collect();
    // Those items still weigh on their robot in the history, so its later loads may read as
    // over capacity: Capacity violations of exactly those robots are the same gap.
    let returners: Vec<String> = alive
        .iter()
        .filter(|b| {
            list.body["requests"]
                .as_array()
                .unwrap()
                .iter()
                .filter(lost_aboard)
                .any(|r| {
                    r["reason"]
                        .as_str()
                        .unwrap_or("")
                        .contains(&format!("robot {b} "))
                })
        })
        .cloned()
        .collect();
    let report = s.check_history().await;
    let broken: Vec<_> = report
        .violations
        .iter()
        .filter(|v| {
            let under_way = v.item.as_ref().is_some_and(|m| unsettled.contains(m));
            let end_of_run = v.rule == baton::check::Rule::Accounting
                || (v.rule == baton::check::Rule::Route && v.action.is_none());
            !(under_way && end_of_run)
        })
        .filter(|v| {
            !v.item
                .as_ref()
                .is_some_and(|m| lost_by_returner.contains(m))
        })
        .filter(|v| {
            !(v.rule == baton::check::Rule::Capacity
                && v.robot.as_ref().is_some_and(|b| returners.contains(b)))
        })
        .collect();
    assert!(broken.is_empty(), "{broken:?}");
    s.shutdown().await;
}
