//! Bad input: each a clear 4xx with a machine-readable code, and the state unchanged.

mod common;

use common::{start, TestServer};
use serde_json::{json, Value};

fn req(pickup: &str, dropoff: &str) -> Value {
    json!({ "pickup": pickup, "dropoff": dropoff, "window": "soft" })
}

/// Counters and the log length before and after must be equal.
async fn unchanged<F, Fut>(s: &TestServer, f: F)
where
    F: FnOnce() -> Fut,
    Fut: std::future::Future<Output = ()>,
{
    let before = s.stats().await;
    let sched = s.get("/api/v1/schedule", &s.operator).await.body;
    f().await;
    let after = s.stats().await;
    assert_eq!(before["log_entries"], after["log_entries"], "the log grew");
    assert_eq!(before["requests"], after["requests"]);
    let mut sched2 = s.get("/api/v1/schedule", &s.operator).await.body;
    sched2["now"] = sched["now"].clone();
    for (a, b) in sched2["plans"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .zip(sched["plans"].as_array().unwrap())
    {
        a["now"] = b["now"].clone();
    }
    assert_eq!(sched, sched2, "the schedule changed");
}

fn code(r: &common::Resp) -> &str {
    r.body["code"].as_str().unwrap_or("")
}

#[tokio::test]
async fn malformed_json_is_400_malformed_json() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    unchanged(&s, || async {
        let r = s
            .send(
                s.client
                    .post(s.url("/api/v1/requests"))
                    .bearer_auth(&key)
                    .header("content-type", "application/json")
                    .body("{\"pickup\": \"R101\", "),
            )
            .await;
        assert_eq!(r.status, 400);
        assert_eq!(code(&r), "malformed_json");
        let r = s
            .post(
                "/api/v1/requests",
                &key,
                json!({"pickup": "R101", "dropoff": "R102", "window": "soft", "colour": "red"}),
            )
            .await;
        assert_eq!((r.status, code(&r)), (400, "unknown_field"));
        assert_eq!(r.body["field"], "colour");
        let r = s
            .post(
                "/api/v1/requests",
                &key,
                json!({"pickup": "R101", "window": "soft"}),
            )
            .await;
        assert_eq!((r.status, code(&r)), (400, "missing_field"));
        assert_eq!(r.body["field"], "dropoff");
        let r = s
            .post(
                "/api/v1/requests",
                &key,
                json!({"pickup": "R101", "dropoff": "R102", "window": "firm"}),
            )
            .await;
        assert_eq!(r.status, 400);
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn unknown_node_is_422_unknown_node() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    unchanged(&s, || async {
        let r = s.post("/api/v1/requests", &key, req("R999", "R101")).await;
        assert_eq!((r.status, code(&r)), (422, "unknown_node"));
        assert_eq!(r.body["field"], "pickup");
        let r = s.post("/api/v1/requests", &key, req("R101", "attic")).await;
        assert_eq!(r.body["field"], "dropoff");
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn inverted_and_past_windows_are_refused() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    s.engine.clock.set(1000.0);
    unchanged(&s, || async {
        let mut b = req("R101", "R102");
        b["earliest"] = json!(1200);
        b["latest"] = json!(1100);
        let r = s.post("/api/v1/requests", &key, b).await;
        assert_eq!((r.status, code(&r)), (422, "inverted_window"));
        assert_eq!(r.body["field"], "latest");
        let mut b = req("R101", "R102");
        b["earliest"] = json!(100);
        b["latest"] = json!(500);
        b["window"] = json!("hard");
        let r = s.post("/api/v1/requests", &key, b).await;
        assert_eq!((r.status, code(&r)), (422, "past_window"));
        let mut b = req("R101", "R102");
        b["size"] = json!(0);
        let r = s.post("/api/v1/requests", &key, b).await;
        assert_eq!((r.status, code(&r)), (422, "invalid_value"));
        assert_eq!(r.body["field"], "size");
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn oversized_body_is_413() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    unchanged(&s, || async {
        let big = format!("{{\"pickup\": \"R101\", \"dropoff\": \"R102\", \"window\": \"soft\", \"pad\": \"{}\"}}", "x".repeat(70 * 1024));
        let r = s
            .send(
                s.client
                    .post(s.url("/api/v1/requests"))
                    .bearer_auth(&key)
                    .header("content-type", "application/json")
                    .body(big),
            )
            .await;
        assert_eq!((r.status, code(&r)), (413, "body_too_large"));
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn missing_or_wrong_credentials_are_401_before_the_body() {
    let s = start(0.0).await;
    unchanged(&s, || async {
        let r = s
            .send(
                s.client
                    .post(s.url("/api/v1/requests"))
                    .json(&req("R101", "R102")),
            )
            .await;
        assert_eq!((r.status, code(&r)), (401, "unauthorized"));
        let r = s
            .post("/api/v1/requests", "pk_not_a_key", req("R101", "R102"))
            .await;
        assert_eq!((r.status, code(&r)), (401, "unauthorized"));
        // A malformed body with wrong credentials is still a 401: credentials come first.
        let r = s
            .send(
                s.client
                    .post(s.url("/api/v1/requests"))
                    .bearer_auth("nope")
                    .body("{not json"),
            )
            .await;
        assert_eq!(r.status, 401);
        let r = s.get("/api/v1/schedule", "nope").await;
        assert_eq!(r.status, 401);
        // The operator's routes refuse people.
        let key = s.person("ann").await;
        let r = s.post("/api/v1/robots/bot-1/dead", &key, json!({})).await;
        assert_eq!((r.status, code(&r)), (403, "forbidden"));
        let r = s.get("/api/v1/history", &key).await;
        assert_eq!(r.status, 403);
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn a_robot_cannot_report_for_another_robot() {
    let s = start(0.0).await;
    let t1 = s.robot_token("bot-1");
    unchanged(&s, || async {
        let r = s
            .put("/api/v1/robots/bot-2/state", &t1, json!({ "node": "dock" }))
            .await;
        assert_eq!((r.status, code(&r)), (403, "forbidden"));
        // 403 comes before the body is read.
        let r = s
            .send(
                s.client
                    .put(s.url("/api/v1/robots/bot-2/state"))
                    .bearer_auth(&t1)
                    .body("garbage"),
            )
            .await;
        assert_eq!(r.status, 403);
        let r = s.get("/api/v1/robots/bot-2/plan", &t1).await;
        assert_eq!(r.status, 403);
        // Robots make no requests.
        let r = s.post("/api/v1/requests", &t1, req("R101", "R102")).await;
        assert_eq!(r.status, 403);
    })
    .await;
    // Its own report with an unknown node or action is refused too.
    unchanged(&s, || async {
        let r = s
            .put(
                "/api/v1/robots/bot-1/state",
                &t1,
                json!({ "node": "attic" }),
            )
            .await;
        assert_eq!((r.status, code(&r)), (422, "unknown_node"));
        let r = s
            .put(
                "/api/v1/robots/bot-1/state",
                &t1,
                json!({ "node": "dock", "done": [{"action": 99999}] }),
            )
            .await;
        assert_eq!((r.status, code(&r)), (409, "action_not_in_plan"));
        assert_eq!(r.body["field"], "done[0].action");
        let r = s.put("/api/v1/robots/bot-1/state", &t1, json!({})).await;
        assert_eq!((r.status, code(&r)), (422, "invalid_value"));
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn a_person_cannot_cancel_or_read_someone_elses_request() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    let bob = s.person("bob").await;
    let r = s.post("/api/v1/requests", &ann, req("R101", "R204")).await;
    assert_eq!(r.status, 201, "{:?}", r.body);
    let id = r.body["id"].as_str().unwrap().to_string();
    unchanged(&s, || async {
        let r = s.delete(&format!("/api/v1/requests/{id}"), &bob).await;
        assert_eq!((r.status, code(&r)), (403, "forbidden"));
        let r = s.get(&format!("/api/v1/requests/{id}"), &bob).await;
        assert_eq!(r.status, 403);
        let r = s.get("/api/v1/requests", &bob).await;
        assert_eq!(r.body["requests"].as_array().unwrap().len(), 0);
        let r = s.delete("/api/v1/requests/m77", &bob).await;
        assert_eq!((r.status, code(&r)), (404, "not_found"));
        let r = s.get("/api/v1/requests?status=teleported", &ann).await;
        assert_eq!((r.status, code(&r)), (422, "invalid_value"));
    })
    .await;
    assert_eq!(
        s.get("/api/v1/requests", &ann).await.body["requests"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
    let r = s.delete(&format!("/api/v1/requests/{id}"), &ann).await;
    assert_eq!(r.status, 200);
    assert_eq!(r.body["status"], "cancelled");
    unchanged(&s, || async {
        let r = s.delete(&format!("/api/v1/requests/{id}"), &ann).await;
        assert_eq!((r.status, code(&r)), (409, "not_cancellable"));
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn an_idempotency_key_gives_the_same_answer_and_refuses_another_body() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    let post = |body: Value| {
        s.send(
            s.client
                .post(s.url("/api/v1/requests"))
                .bearer_auth(&ann)
                .header("Idempotency-Key", "k-1")
                .json(&body),
        )
    };
    let first = post(req("R101", "R204")).await;
    assert_eq!(first.status, 201);
    assert!(!first.replayed);
    unchanged(&s, || async {
        let again = post(req("R101", "R204")).await;
        assert_eq!(again.status, 201);
        assert!(again.replayed);
        assert_eq!(again.body, first.body);
        let other = post(req("R102", "R204")).await;
        assert_eq!(
            (other.status, code(&other)),
            (422, "idempotency_key_reused")
        );
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn unknown_routes_and_methods_have_json_errors() {
    let s = start(0.0).await;
    let r = s.get("/api/v1/nothing", &s.operator).await;
    assert_eq!((r.status, code(&r)), (404, "not_found"));
    let r = s.send(s.client.delete(s.url("/api/v1/map"))).await;
    assert_eq!((r.status, code(&r)), (405, "method_not_allowed"));
    s.shutdown().await;
}
