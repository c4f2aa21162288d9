//! Restarting on the same store: requests, item states, robots, plans and revisions come back
//! by replaying the input log, and idempotency keys keep their answers.

mod common;

use baton_server::{Options, Server};
use common::serve;
use serde_json::{json, Value};

fn strip_now(mut v: Value) -> Value {
    v["now"] = Value::Null;
    if let Some(ps) = v["plans"].as_array_mut() {
        for p in ps {
            p["now"] = Value::Null;
        }
    }
    v
}

#[tokio::test]
async fn a_restart_restores_everything_and_keeps_idempotent_answers() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().to_path_buf();
    let opts = common::office(&path, 0.0);
    let s = serve(dir, opts.clone()).await;
    let ann = s.person("ann").await;
    let mut answers = Vec::new();
    for (i, (p, d)) in [("mailroom", "R204"), ("kitchen", "lab"), ("R101", "R202")]
        .iter()
        .enumerate()
    {
        s.engine.clock.set(i as f64 * 5.0);
        let r = s
            .send(
                s.client
                    .post(s.url("/api/v1/requests"))
                    .bearer_auth(&ann)
                    .header("Idempotency-Key", format!("key-{i}"))
                    .json(&json!({"pickup": p, "dropoff": d, "window": "soft"})),
            )
            .await;
        assert_eq!(r.status, 201);
        answers.push(r.body);
    }
    // Robots report; one picks an item up; one request is cancelled.
    s.engine.clock.set(30.0);
    for b in ["bot-1", "bot-2", "bot-3", "bot-4"] {
        s.put(
            &format!("/api/v1/robots/{b}/state"),
            &s.robot_token(b),
            json!({"node": "dock"}),
        )
        .await;
    }
    let r = s
        .delete(
            &format!("/api/v1/requests/{}", answers[2]["id"].as_str().unwrap()),
            &ann,
        )
        .await;
    assert_eq!(r.status, 200);
    let sched = strip_now(s.get("/api/v1/schedule", &s.operator).await.body);
    let reqs = s.get("/api/v1/requests", &ann).await.body;
    let robots = s.get("/api/v1/robots", &s.operator).await.body;
    let history = s.get("/api/v1/history", &s.operator).await.body;
    let operator = s.operator.clone();
    let tokens = s.robots.clone();
    let dir = s.stop_keeping_dir().await;

    // Same store, same secrets.
    let server = Server::open(Options { ..opts }).unwrap();
    assert!(
        server.secrets.operator.is_none(),
        "an existing store keeps its operator token"
    );
    assert!(
        server.revision_mismatches.is_empty(),
        "{:?}",
        server.revision_mismatches
    );
    assert!(server.replayed > 0);
    drop(server);
    let mut s2 = serve(dir, common::office(&path, 0.0)).await;
    s2.operator = operator;
    s2.robots = tokens;
    s2.engine.clock.set(30.0);
    assert_eq!(
        strip_now(s2.get("/api/v1/schedule", &s2.operator).await.body),
        sched
    );
    assert_eq!(s2.get("/api/v1/requests", &ann).await.body, reqs);
    assert_eq!(s2.get("/api/v1/robots", &s2.operator).await.body, robots);
    assert_eq!(s2.get("/api/v1/history", &s2.operator).await.body, history);
    // Retries with the same keys get the same answers, and nothing is duplicated.
    for (i, (p, d)) in [("mailroom", "R204"), ("kitchen", "lab"), ("R101", "R202")]
        .iter()
        .enumerate()
    {
        let r = s2
            .send(
                s2.client
                    .post(s2.url("/api/v1/requests"))
                    .bearer_auth(&ann)
                    .header("Idempotency-Key", format!("key-{i}"))
                    .json(&json!({"pickup": p, "dropoff": d, "window": "soft"})),
            )
            .await;
        assert_eq!(r.status, 201);
        assert!(r.replayed);
        assert_eq!(r.body, answers[i]);
    }
    assert_eq!(s2.stats().await["requests"], 3);
    // The robots' tokens still work, and the schema is at its latest version.
    let r = s2
        .put(
            "/api/v1/robots/bot-1/state",
            &s2.robot_token("bot-1"),
            json!({"node": "dock"}),
        )
        .await;
    assert_eq!(r.status, 200);
    let store =
        baton_server::store::Store::open(&path.join("baton.db"), baton_server::Durability::Normal)
            .unwrap();
    assert_eq!(
        store.schema_version().unwrap(),
        baton_server::store::SCHEMA_VERSION
    );
    s2.shutdown().await;
}

/// Posts a soft request from `p` to `d` as `who`.
async fn ask(s: &common::TestServer, who: &str, p: &str, d: &str) -> common::Resp {
    s.post(
        "/api/v1/requests",
        who,
        json!({"pickup": p, "dropoff": d, "window": "soft"}),
    )
    .await
}

#[tokio::test]
async fn the_admission_limit_is_kept_by_the_store_and_replayed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().to_path_buf();
    let mut opts = common::office(&path, 0.0);
    // Four robots, one waiting request each.
    opts.settings.planner.max_waiting_per_robot = Some(1);
    let s = serve(dir, opts).await;
    let ann = s.person("ann").await;
    let trips = [
        ("mailroom", "R204"),
        ("kitchen", "lab"),
        ("R101", "R202"),
        ("printer", "R103"),
    ];
    for (p, d) in trips {
        assert_eq!(ask(&s, &ann, p, d).await.status, 201);
    }
    let r = ask(&s, &ann, "reception", "meeting").await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    assert_eq!(r.body["status"], "rejected");
    let reason = r.body["reason"].as_str().unwrap();
    assert!(reason.contains("saturated"), "{reason}");
    let reqs = s.get("/api/v1/requests", &ann).await.body;
    let operator = s.operator.clone();
    let dir = s.stop_keeping_dir().await;

    // Reopened with other settings: the store keeps the limit it was made with.
    let mut other = common::office(&path, 0.0);
    other.settings.planner.max_waiting_per_robot = None;
    let mut s2 = serve(dir, other).await;
    s2.operator = operator;
    assert_eq!(s2.engine.planner.max_waiting_per_robot, Some(1));
    assert_eq!(s2.get("/api/v1/requests", &ann).await.body, reqs);
    let r = ask(&s2, &ann, "reception", "meeting").await;
    assert_eq!(r.body["status"], "rejected", "{:?}", r.body);
    assert_eq!(s2.stats().await["accepted"], 4);
    s2.shutdown().await;
}

#[tokio::test]
async fn a_new_store_has_the_default_admission_limit() {
    let s = common::start(0.0).await;
    assert_eq!(
        s.engine.planner.max_waiting_per_robot,
        Some(baton_server::DEFAULT_MAX_WAITING)
    );
    s.shutdown().await;
}

/// While one server has a store open, a second `Server::open` on it fails with `InUse`, naming
/// this process, and changes nothing in the store; once the first has stopped it opens.
#[tokio::test]
async fn a_store_in_use_is_refused_to_a_second_server() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().to_path_buf();
    let opts = common::office(&path, 0.0);
    let s = serve(dir, opts.clone()).await;
    let ann = s.person("ann").await;
    assert_eq!(ask(&s, &ann, "mailroom", "R204").await.status, 201);
    let db = path.join("baton.db");
    let ops = || {
        baton_server::store::Store::open(&db, baton_server::Durability::Normal)
            .unwrap()
            .ops()
            .unwrap()
            .len()
    };
    let before = ops();

    let err = match Server::open(opts.clone()) {
        Ok(_) => panic!("a second server opened a store in use"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains(&format!(
            "is in use by another baton server (pid {})",
            std::process::id()
        )),
        "{err}"
    );
    assert_eq!(ops(), before);
    let reqs = s.get("/api/v1/requests", &ann).await.body;
    assert_eq!(reqs["requests"].as_array().unwrap().len(), 1);

    let dir = s.stop_keeping_dir().await;
    let server = Server::open(opts).expect("the store is free once its server stopped");
    server.engine.stop();
    drop(dir);
}
