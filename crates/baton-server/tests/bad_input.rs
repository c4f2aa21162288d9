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
async fn malformed_json_is_400_and_names_what_it_can() {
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
        assert_eq!((r.status, code(&r)), (422, "invalid_value"));
        assert_eq!(r.body["field"], "window");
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
async fn a_dropoff_at_the_pickup_is_422_naming_the_dropoff() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    unchanged(&s, || async {
        // Also when typed in another case: "r101" is R101.
        for (p, d) in [("R101", "R101"), ("R101", "r101")] {
            let r = s.post("/api/v1/requests", &key, req(p, d)).await;
            assert_eq!((r.status, code(&r)), (422, "invalid_value"), "{:?}", r.body);
            assert_eq!(r.body["field"], "dropoff");
            let msg = r.body["message"].as_str().unwrap();
            assert!(msg.contains("the dropoff is the pickup (R101)"), "{msg}");
        }
    })
    .await;
    let r = s.post("/api/v1/requests", &key, req("R101", "R102")).await;
    assert_eq!(r.status, 201);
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

/// Sends `body` as raw bytes.
async fn raw(
    s: &TestServer,
    method: reqwest::Method,
    path: &str,
    token: &str,
    body: Vec<u8>,
) -> common::Resp {
    s.send(
        s.client
            .request(method, s.url(path))
            .bearer_auth(token)
            .header("content-type", "application/json")
            .body(body),
    )
    .await
}

/// `(status, code, field)` of an answer.
fn err(r: &common::Resp) -> (u16, &str, &str) {
    (
        r.status,
        r.body["code"].as_str().unwrap_or("?"),
        r.body["field"].as_str().unwrap_or("?"),
    )
}

/// Every case is `(body, status, code, field)`, sent as raw bytes.
async fn each_refused(
    s: &TestServer,
    method: reqwest::Method,
    path: &str,
    token: &str,
    cases: &[(&str, u16, &str, &str)],
) {
    for &(body, status, code, field) in cases {
        let r = raw(s, method.clone(), path, token, body.as_bytes().to_vec()).await;
        assert_eq!(
            err(&r),
            (status, code, field),
            "{method} {path} {body}: {:?}",
            r.body
        );
        let msg = r.body["message"].as_str().unwrap_or("");
        assert!(!msg.is_empty(), "{body}: no message");
    }
}

#[tokio::test]
async fn request_bodies_name_the_field_of_every_type_and_range_error() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    s.engine.clock.set(1000.0);
    let post = reqwest::Method::POST;
    unchanged(&s, || async {
        each_refused(&s, post.clone(), "/api/v1/requests", &key, &[
            // Wrong types.
            (r#"{"pickup": 5, "dropoff": "R102", "window": "soft"}"#, 400, "wrong_type", "pickup"),
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "soft", "size": "2"}"#, 400, "wrong_type", "size"),
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "soft", "size": 1.5}"#, 400, "wrong_type", "size"),
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "soft", "earliest": "soon"}"#, 400, "wrong_type", "earliest"),
            (r#"{"pickup": "R101", "dropoff": "R102", "window": 3}"#, 400, "wrong_type", "window"),
            (r#"["R101", "R102"]"#, 400, "wrong_type", ""),
            // Out of range for the type.
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "soft", "size": -1}"#, 422, "invalid_value", "size"),
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "soft", "size": 4294967296}"#, 422, "invalid_value", "size"),
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "firm"}"#, 422, "invalid_value", "window"),
            // Numbers JSON cannot carry, or the server cannot use.
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "soft", "earliest": NaN}"#, 400, "malformed_json", "earliest"),
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "soft", "latest": Infinity}"#, 400, "malformed_json", "latest"),
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "soft", "latest": 1e400}"#, 422, "invalid_value", "latest"),
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "soft", "earliest": -1e400}"#, 422, "invalid_value", "earliest"),
            // A key given twice.
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "soft", "pickup": "R103"}"#, 400, "duplicate_field", "pickup"),
            // Not JSON at all, and JSON followed by more.
            (r#"{"pickup": "R101", "#, 400, "malformed_json", ""),
            (r#"{"pickup": "R101", "dropoff": "R102", "window": "soft"} {}"#, 400, "malformed_json", ""),
            ("", 400, "malformed_json", ""),
        ]).await;
        let r = raw(&s, post.clone(), "/api/v1/requests", &key, b"{\"pickup\": \"R1\xc3\x28\", \"dropoff\": \"R102\", \"window\": \"soft\"}".to_vec()).await;
        assert_eq!(err(&r), (400, "invalid_utf8", ""));
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn absurd_request_times_are_refused_with_the_field() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    s.engine.clock.set(1000.0);
    let with = |f: &[(&str, Value)]| {
        let mut b = req("R101", "R102");
        for (k, v) in f {
            b[*k] = v.clone();
        }
        b
    };
    unchanged(&s, || async {
        let cases = [
            (with(&[("earliest", json!(1e300))]), "earliest"),
            (with(&[("earliest", json!(1e12))]), "earliest"),
            (with(&[("earliest", json!(-1e300))]), "earliest"),
            (with(&[("earliest", json!(-1))]), "earliest"),
            (
                with(&[("latest", json!(1e308)), ("window", json!("hard"))]),
                "latest",
            ),
            // 31 days ahead: past the default horizon of 30 days.
            (
                with(&[("earliest", json!(1000.0 + 31.0 * 86400.0))]),
                "earliest",
            ),
            (
                with(&[("latest", json!(1000.0 + 31.0 * 86400.0))]),
                "latest",
            ),
        ];
        for (b, field) in cases {
            let r = s.post("/api/v1/requests", &key, b.clone()).await;
            assert_eq!(err(&r), (422, "invalid_value", field), "{b}: {:?}", r.body);
        }
        // The horizon is said in words, not only in seconds.
        let r = s
            .post("/api/v1/requests", &key, with(&[("earliest", json!(1e12))]))
            .await;
        let msg = r.body["message"].as_str().unwrap();
        assert!(msg.contains("horizon of 30 d"), "{msg}");
    })
    .await;
    // Within the horizon is fine.
    let r = s
        .post(
            "/api/v1/requests",
            &key,
            with(&[("earliest", json!(1000.0 + 29.0 * 86400.0))]),
        )
        .await;
    // Admitted: the planner answers it (accepted, or rejected with a reason), no 4xx.
    assert!(r.status == 200 || r.status == 201, "{:?}", r.body);
    assert_eq!(s.stats().await["requests"], 1);
    s.shutdown().await;
}

#[tokio::test]
async fn absurd_robots_are_refused_with_the_field() {
    let s = start(0.0).await;
    let op = s.operator.clone();
    let robot = |id: &str| json!({"id": id, "start": "dock", "capacity": 2, "speed": 1.0});
    unchanged(&s, || async {
        for id in [
            "..",
            "bot-1 ",
            "bot\u{200b}1",
            "bot\u{202e}1",
            "<b>bot</b>",
            "",
            "a/b",
            &"x".repeat(65),
        ] {
            let r = s.post("/api/v1/robots", &op, robot(id)).await;
            assert_eq!(
                err(&r),
                (422, "invalid_value", "id"),
                "{id:?}: {:?}",
                r.body
            );
        }
        let mut b = robot("bot-9");
        b["capacity"] = json!(4_000_000_000u64);
        b["speed"] = json!(1e308);
        let r = s.post("/api/v1/robots", &op, b).await;
        assert_eq!(err(&r), (422, "invalid_value", "capacity"));
        let cases: [(&str, Value, u16, &str); 9] = [
            ("capacity", json!(0), 422, "invalid_value"),
            ("capacity", json!(-1), 422, "invalid_value"),
            ("capacity", json!(4e9), 400, "wrong_type"),
            ("capacity", json!("2"), 400, "wrong_type"),
            ("speed", json!(1e308), 422, "invalid_value"),
            ("speed", json!(0), 422, "invalid_value"),
            ("speed", json!("fast"), 400, "wrong_type"),
            ("budget", json!(-5), 422, "invalid_value"),
            ("budget", json!(1e300), 422, "invalid_value"),
        ];
        for (field, v, status, code) in cases {
            let mut b = robot("bot-9");
            b[field] = v.clone();
            let r = s.post("/api/v1/robots", &op, b).await;
            assert_eq!(
                err(&r),
                (status, code, field),
                "{field} = {v}: {:?}",
                r.body
            );
        }
        each_refused(
            &s,
            reqwest::Method::POST,
            "/api/v1/robots",
            &op,
            &[
                (
                    r#"{"id": "bot-9", "start": "dock", "capacity": 2, "speed": NaN}"#,
                    400,
                    "malformed_json",
                    "speed",
                ),
                (
                    r#"{"id": "bot-9", "start": "dock", "capacity": 2, "speed": 1e400}"#,
                    422,
                    "invalid_value",
                    "speed",
                ),
                (
                    r#"{"id": "bot-9", "id": "bot-8", "start": "dock", "capacity": 2, "speed": 1}"#,
                    400,
                    "duplicate_field",
                    "id",
                ),
            ],
        )
        .await;
    })
    .await;
    // A valid robot still registers.
    let r = s.post("/api/v1/robots", &op, robot("bot-9.b_2")).await;
    assert_eq!(r.status, 201, "{:?}", r.body);
    s.shutdown().await;
}

#[tokio::test]
async fn absurd_person_names_are_refused_and_names_are_trimmed() {
    let s = start(0.0).await;
    let op = s.operator.clone();
    unchanged(&s, || async {
        let long = "x".repeat(60 * 1024);
        for name in [
            "",
            "   ",
            long.as_str(),
            "ann\u{0}",
            "ann\u{1b}[31m",
            "a\u{200b}nn",
            "a\u{202e}nn",
            "ann\nbob",
        ] {
            let r = s.post("/api/v1/people", &op, json!({ "name": name })).await;
            assert_eq!(
                err(&r),
                (422, "invalid_value", "name"),
                "{:?}: {:?}",
                name.get(..20),
                r.body
            );
        }
        let r = s.post("/api/v1/people", &op, json!({ "name": 5 })).await;
        assert_eq!(err(&r), (400, "wrong_type", "name"));
        let r = s.post("/api/v1/people", &op, json!({})).await;
        assert_eq!(err(&r), (400, "missing_field", "name"));
    })
    .await;
    let r = s
        .post("/api/v1/people", &op, json!({ "name": "  Zoë Ann  " }))
        .await;
    assert_eq!(r.status, 201, "{:?}", r.body);
    assert!(baton_server::ids::valid_id(r.body["id"].as_str().unwrap()));
    s.shutdown().await;
}

#[tokio::test]
async fn robot_reports_name_the_field_of_type_and_range_errors() {
    let s = start(0.0).await;
    let t1 = s.robot_token("bot-1");
    let put = reqwest::Method::PUT;
    unchanged(&s, || async {
        each_refused(
            &s,
            put.clone(),
            "/api/v1/robots/bot-1/state",
            &t1,
            &[
                (r#"{"node": 7}"#, 400, "wrong_type", "node"),
                (
                    r#"{"node": "dock", "busy_until": "later"}"#,
                    400,
                    "wrong_type",
                    "busy_until",
                ),
                (
                    r#"{"node": "dock", "busy_until": 1e400}"#,
                    422,
                    "invalid_value",
                    "busy_until",
                ),
                (
                    r#"{"node": "dock", "done": {"action": 1}}"#,
                    400,
                    "wrong_type",
                    "done",
                ),
                (
                    r#"{"node": "dock", "done": [{"action": "x"}]}"#,
                    400,
                    "wrong_type",
                    "done[0].action",
                ),
                (
                    r#"{"node": "dock", "done": [{"action": -1}]}"#,
                    422,
                    "invalid_value",
                    "done[0].action",
                ),
                (
                    r#"{"node": "dock", "done": [{"action": 1, "time": NaN}]}"#,
                    400,
                    "malformed_json",
                    "done[0].time",
                ),
                (
                    r#"{"position": {"node": "dock", "next": "cx", "arrival": "soon"}}"#,
                    400,
                    "wrong_type",
                    "position.arrival",
                ),
                (
                    r#"{"position": {"node": "dock", "next": "cx"}}"#,
                    400,
                    "missing_field",
                    "position.arrival",
                ),
                (
                    r#"{"position": {"node": "dock", "next": "cx", "arrival": 5, "next": "cs0"}}"#,
                    400,
                    "duplicate_field",
                    "position.next",
                ),
                (
                    r#"{"node": "dock", "node": "cx"}"#,
                    400,
                    "duplicate_field",
                    "node",
                ),
                (
                    r#"{"node": "dock", "position": {"node": "dock", "next": "cx", "arrival": 5}}"#,
                    422,
                    "invalid_value",
                    "position",
                ),
                (
                    r#"{"position": {"node": "dock", "next": "cx", "arrival": 5}, "busy_until": 9}"#,
                    422,
                    "invalid_value",
                    "busy_until",
                ),
                (
                    r#"{"node": "dock", "held": "m1"}"#,
                    400,
                    "wrong_type",
                    "held",
                ),
                (
                    r#"{"node": "dock", "held": ["m99"]}"#,
                    422,
                    "invalid_value",
                    "held[0]",
                ),
            ],
        )
        .await;
        // An unknown node to drive to is named as `position.next`, not `node`.
        let r = s
            .put(
                "/api/v1/robots/bot-1/state",
                &t1,
                json!({"position": {"node": "dock", "next": "attic", "arrival": 5}}),
            )
            .await;
        assert_eq!(
            err(&r),
            (422, "unknown_node", "position.next"),
            "{:?}",
            r.body
        );
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn query_strings_and_path_ids_answer_json_errors() {
    let s = start(0.0).await;
    let t1 = s.robot_token("bot-1");
    let ann = s.person("ann").await;
    unchanged(&s, || async {
        for (q, field) in [
            ("after=abc", "after"),
            ("after=-1", "after"),
            ("after=99999999999999999999999", "after"),
            ("after=1&wait=soon", "wait"),
            ("after=1&wait=-1", "wait"),
            ("after=1&wait=NaN", "wait"),
        ] {
            let r = s.get(&format!("/api/v1/robots/bot-1/plan?{q}"), &t1).await;
            assert_eq!(err(&r), (422, "invalid_value", field), "{q}: {:?}", r.body);
        }
        let r = s
            .get("/api/v1/robots/bot-1/plan?after=1&after=2", &t1)
            .await;
        assert_eq!(err(&r), (400, "duplicate_field", "after"));
        let r = s.get("/api/v1/requests?status=teleported", &ann).await;
        assert_eq!(err(&r), (422, "invalid_value", "status"));
        // Path ids follow the id grammar.
        for path in [
            "/api/v1/requests/a%20b",
            "/api/v1/requests/m1%E2%80%8B",
            "/api/v1/robots/bot%E2%80%8B1",
            "/api/v1/robots/%3Cb%3E",
        ] {
            let r = s.get(path, &s.operator).await;
            assert_eq!(
                err(&r),
                (422, "invalid_value", "id"),
                "{path}: {:?}",
                r.body
            );
        }
        let r = s.delete("/api/v1/requests/m1%00", &ann).await;
        assert_eq!(err(&r), (422, "invalid_value", "id"));
        let r = s
            .post("/api/v1/robots/bot%201/dead", &s.operator, json!({}))
            .await;
        assert_eq!(err(&r), (422, "invalid_value", "id"));
        // A valid id that names nothing is still a 404.
        let r = s.get("/api/v1/robots/bot-77", &s.operator).await;
        assert_eq!(err(&r).0, 404);
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn a_malformed_idempotency_key_is_refused_at_its_header_and_changes_nothing() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    unchanged(&s, || async {
        for key in ["x".repeat(201), String::new(), "a b".into(), "ü".into()] {
            let r = s
                .send(
                    s.client
                        .post(s.url("/api/v1/requests"))
                        .bearer_auth(&ann)
                        .header("Idempotency-Key", key.as_bytes())
                        .json(&json!({"pickup": "R101", "dropoff": "R204", "window": "soft"})),
                )
                .await;
            assert_eq!(
                err(&r),
                (422, "invalid_value", "Idempotency-Key"),
                "{key:?}: {:?}",
                r.body
            );
        }
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn an_idempotency_key_compares_the_parsed_request_not_its_bytes() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    let post = |body: &str| {
        s.send(
            s.client
                .post(s.url("/api/v1/requests"))
                .bearer_auth(&ann)
                .header("Idempotency-Key", "k-ws")
                .header("content-type", "application/json")
                .body(body.to_string()),
        )
    };
    let first = post(r#"{"pickup":"R101","dropoff":"R204","window":"soft","latest":600}"#).await;
    assert_eq!(first.status, 201, "{:?}", first.body);
    unchanged(&s, || async {
        for same in [
            "{\n  \"pickup\": \"R101\",\n  \"dropoff\": \"R204\",\n  \"window\": \"soft\",\n  \"latest\": 600\n}",
            r#"{"window":"soft","latest":600.0,"dropoff":"R204","pickup":"R101"}"#,
            r#"{"pickup":"R101","dropoff":"R204","window":"soft","latest":6e2,"size":1}"#,
        ] {
            let again = post(same).await;
            assert_eq!(again.status, 201, "{same}");
            assert!(again.replayed, "{same}");
            assert_eq!(again.body, first.body);
        }
        let other = post(r#"{"pickup":"R101","dropoff":"R204","window":"soft","latest":601}"#).await;
        assert_eq!(err(&other), (422, "idempotency_key_reused", "Idempotency-Key"));
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn an_answer_stored_with_a_raw_body_hash_still_replays_the_same_bytes() {
    // Versions before the parsed comparison stored the hash of the raw body. Such a row is
    // made here by rewriting a fresh one, then the server restarts on the store.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().to_path_buf();
    let s = common::serve(dir, common::office(&path, 0.0)).await;
    let ann = s.person("ann").await;
    let bytes = r#"{"pickup": "R101", "dropoff": "R204", "window": "soft"}"#;
    async fn post(s: &TestServer, key: &str, body: &str) -> common::Resp {
        let req = s
            .client
            .post(s.url("/api/v1/requests"))
            .bearer_auth(key)
            .header("Idempotency-Key", "old-key")
            .header("content-type", "application/json")
            .body(body.to_string());
        s.send(req).await
    }
    let first = post(&s, &ann, bytes).await;
    assert_eq!(first.status, 201);
    let (operator, robots) = (s.operator.clone(), s.robots.clone());
    let dir = s.stop_keeping_dir().await;
    {
        let db = rusqlite::Connection::open(path.join("baton.db")).unwrap();
        let legacy = baton_server::auth::hash_secret(bytes);
        let n = db
            .execute(
                "UPDATE answers SET body_hash = ?1 WHERE key = 'old-key'",
                [&legacy],
            )
            .unwrap();
        assert_eq!(n, 1);
    }
    let mut s2 = common::serve(dir, common::office(&path, 0.0)).await;
    s2.operator = operator;
    s2.robots = robots;
    let again = post(&s2, &ann, bytes).await;
    assert_eq!(again.status, 201);
    assert!(again.replayed);
    assert_eq!(again.body, first.body);
    let other = post(
        &s2,
        &ann,
        r#"{"pickup": "R102", "dropoff": "R204", "window": "soft"}"#,
    )
    .await;
    assert_eq!(
        err(&other),
        (422, "idempotency_key_reused", "Idempotency-Key")
    );
    assert_eq!(s2.stats().await["requests"], 1);
    s2.shutdown().await;
}

#[tokio::test]
async fn reasons_say_clock_times_and_durations() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    s.engine.clock.set(1.0);
    // A hard window no robot can meet: rejected, with the deadline and the earliest possible
    // delivery as clock times and the gap as a duration.
    let mut b = req("mailroom", "R204");
    b["window"] = json!("hard");
    b["latest"] = json!(6.5);
    let r = s.post("/api/v1/requests", &key, b).await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    let reason = r.body["reason"].as_str().unwrap();
    assert!(
        reason.starts_with(
            "cannot be delivered by 00:00:07 UTC: the earliest a robot can deliver it is 00:"
        ),
        "{reason}"
    );
    assert!(reason.ends_with("after the deadline"), "{reason}");
    assert!(
        reason.contains(" min ") || reason.contains(" s after"),
        "{reason}"
    );
    assert!(!reason.contains("6.5"), "{reason}");
    // The same reason on a later read.
    let id = r.body["id"].as_str().unwrap();
    let later = s.get(&format!("/api/v1/requests/{id}"), &key).await;
    assert_eq!(later.body["reason"], r.body["reason"]);
    // The server's own refusals too.
    s.engine.clock.set(1000.0);
    let mut b = req("R101", "R102");
    b["earliest"] = json!(100);
    b["latest"] = json!(500);
    let r = s.post("/api/v1/requests", &key, b).await;
    assert_eq!(err(&r), (422, "past_window", "latest"));
    let msg = r.body["message"].as_str().unwrap();
    assert!(
        msg.contains("00:08:20 UTC") && msg.contains("8 min 20 s ago"),
        "{msg}"
    );
    s.shutdown().await;
}

#[test]
fn a_core_with_a_wall_clock_says_its_times() {
    use baton_server::core::Core;
    use baton_server::ops::{ItemSpec, Op};
    let mut core = Core::new(baton_server::setup::demo_scenario(), Default::default());
    // Server time 0 is 2025-01-01 10:00:00 UTC.
    core.set_clock(1_735_725_600.0, 1.0);
    let spec = ItemSpec {
        pickup: "mailroom".into(),
        dropoff: "R204".into(),
        earliest: 0.0,
        latest: 60.0,
        hard: true,
        size: 1,
    };
    let op = Op::Request {
        person: "ann".into(),
        key: None,
        body_hash: String::new(),
        spec,
    };
    let m = core.apply(0.0, &op).unwrap().item.unwrap();
    let view = core.request_view(m);
    let reason = view.reason.unwrap();
    assert!(
        reason.starts_with(
            "cannot be delivered by 10:01:00 UTC: the earliest a robot can deliver it is 10:"
        ),
        "{reason}"
    );
    // Past the horizon, said as a duration.
    core.set_horizon(3600.0);
    let far = ItemSpec {
        pickup: "R101".into(),
        dropoff: "R102".into(),
        earliest: 7200.0,
        latest: 7800.0,
        hard: false,
        size: 1,
    };
    let e = core.admit_request(0.0, &far).unwrap_err();
    assert_eq!((e.code, e.field.as_str()), ("invalid_value", "earliest"));
    assert!(
        e.message
            .contains("2 h from now, beyond the horizon of 1 h"),
        "{}",
        e.message
    );
}

/// A report's `held` list is a claim: more items than the robot carries, an id that names no
/// request, or one listed twice is refused at its entry and changes nothing; a known item the
/// server believes elsewhere is not (custody comes from `done`).
#[tokio::test]
async fn a_held_list_that_cannot_be_true_is_refused_at_its_entry() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    let r = s
        .post("/api/v1/requests", &key, req("mailroom", "R204"))
        .await;
    assert_eq!(r.status, 201);
    let t1 = s.robot_token("bot-1");
    let many: Vec<String> = (1..=5000).map(|i| format!("m{i}")).collect();
    unchanged(&s, || async {
        for (held, field) in [
            (json!(many), "held"),
            (json!(["m1", "m1"]), "held[1]"),
            (json!(["m1", "m2"]), "held[1]"),
            (json!(["x"]), "held[0]"),
        ] {
            let body = json!({"node": "dock", "held": held});
            let r = s.put("/api/v1/robots/bot-1/state", &t1, body).await;
            assert_eq!((r.status, code(&r)), (422, "invalid_value"), "{:?}", r.body);
            assert_eq!(r.body["field"], field, "{:?}", r.body);
        }
    })
    .await;
    let body = json!({"node": "dock", "held": ["m1"]});
    let r = s.put("/api/v1/robots/bot-1/state", &t1, body).await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    s.shutdown().await;
}
