//! Place names as people type them (issue 24): the request API and the edge API match a place
//! exactly first, then the one name equal to it without regard to case; a near miss is refused
//! with suggestions in plain words (no pointers to API documents), naming the field, and a
//! refused call changes nothing. Who made a request is recorded with it (`by`).

mod common;

use common::{start, Resp, TestServer};
use serde_json::{json, Value};

fn req(pickup: &str, dropoff: &str) -> Value {
    json!({"pickup": pickup, "dropoff": dropoff, "window": "soft"})
}

fn err(r: &Resp) -> (u16, &str, &str) {
    (
        r.status,
        r.body["code"].as_str().unwrap_or(""),
        r.body["field"].as_str().unwrap_or(""),
    )
}

/// Runs `f` and checks that the server's log, requests and event sequence did not move.
async fn unchanged<F, Fut>(s: &TestServer, f: F)
where
    F: FnOnce() -> Fut,
    Fut: std::future::Future<Output = ()>,
{
    let before = s.stats().await;
    let map = s.get("/api/v1/map", &s.operator).await.body;
    let seq = s.get("/api/v1/schedule", &s.operator).await.body["last_event"].clone();
    f().await;
    let after = s.stats().await;
    assert_eq!(before["log_entries"], after["log_entries"], "the log grew");
    assert_eq!(before["requests"], after["requests"], "a request was made");
    assert_eq!(map, s.get("/api/v1/map", &s.operator).await.body);
    let seq2 = s.get("/api/v1/schedule", &s.operator).await.body["last_event"].clone();
    assert_eq!(seq, seq2, "an event was sent");
}

#[tokio::test]
async fn place_names_match_without_regard_to_case() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    let r = s
        .post("/api/v1/requests", &key, req("MailRoom", "r204"))
        .await;
    assert_eq!(r.status, 201, "{}", r.body);
    // The map's spelling, in the answer and in the list.
    assert_eq!(
        (&r.body["pickup"], &r.body["dropoff"]),
        (&json!("mailroom"), &json!("R204"))
    );
    let id = r.body["id"].as_str().unwrap().to_string();
    let got = s.get(&format!("/api/v1/requests/{id}"), &key).await;
    assert_eq!(
        (&got.body["pickup"], &got.body["dropoff"]),
        (&json!("mailroom"), &json!("R204"))
    );
    // Spaces around a name do not matter either; exact names still work.
    let r = s
        .post("/api/v1/requests", &key, req(" LAB ", "kitchen"))
        .await;
    assert_eq!((r.status, &r.body["pickup"]), (201, &json!("lab")));
    s.shutdown().await;
}

#[tokio::test]
async fn an_idempotent_retry_in_other_case_is_the_same_request() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    let post = |body: Value| {
        s.client
            .post(s.url("/api/v1/requests"))
            .bearer_auth(&key)
            .header("Idempotency-Key", "k-case")
            .json(&body)
    };
    let first = s.send(post(req("Lab", "Kitchen"))).await;
    assert_eq!(first.status, 201, "{}", first.body);
    let again = s.send(post(req("lab", "kitchen"))).await;
    assert_eq!(again.status, 201);
    assert_eq!(first.body["id"], again.body["id"], "the same request");
    assert_eq!(s.stats().await["requests"], 1);
    s.shutdown().await;
}

#[tokio::test]
async fn a_near_miss_is_refused_in_plain_words_with_a_suggestion() {
    let s = start(0.0).await;
    let key = s.person("ann").await;
    unchanged(&s, || async {
        let r = s
            .post("/api/v1/requests", &key, req("mailrom", "R204"))
            .await;
        assert_eq!(err(&r), (422, "unknown_node", "pickup"));
        let msg = r.body["message"].as_str().unwrap();
        assert_eq!(
            msg,
            "`pickup`: there is no place called “mailrom”; did you mean “mailroom”?"
        );
        let r = s
            .post("/api/v1/requests", &key, req("R204", "kitchn"))
            .await;
        assert_eq!(err(&r), (422, "unknown_node", "dropoff"));
        assert!(
            r.body["message"]
                .as_str()
                .unwrap()
                .ends_with("did you mean “kitchen”?"),
            "{}",
            r.body
        );
        // Nothing near: no suggestion, and never a pointer to the API's documents.
        let r = s
            .post("/api/v1/requests", &key, req("the moon", "R204"))
            .await;
        assert_eq!(err(&r), (422, "unknown_node", "pickup"));
        let msg = r.body["message"].as_str().unwrap();
        assert_eq!(msg, "`pickup`: there is no place called “the moon”");
        let r = s.post("/api/v1/requests", &key, req("", "R204")).await;
        assert_eq!(err(&r), (422, "unknown_node", "pickup"));
        assert!(
            r.body["message"].as_str().unwrap().contains("is empty"),
            "{}",
            r.body
        );
        // The pickup unknown and the dropoff too: the first field at fault is named.
        let r = s
            .post("/api/v1/requests", &key, req("atic", "nowhere"))
            .await;
        assert_eq!(err(&r), (422, "unknown_node", "pickup"));
        assert!(
            !r.body["message"].as_str().unwrap().contains("GET"),
            "{}",
            r.body
        );
    })
    .await;
    s.shutdown().await;
}

#[tokio::test]
async fn edges_take_place_names_in_any_case_too() {
    let s = start(0.0).await;
    let r = s
        .post(
            "/api/v1/map/edges/block",
            &s.operator,
            json!({"from": "CS3", "to": "CX"}),
        )
        .await;
    assert_eq!(r.status, 200, "{}", r.body);
    // Blocked under the map's spelling.
    let blocked = &r.body["blocked"];
    assert_eq!(blocked.as_array().unwrap().len(), 1, "{}", r.body);
    let ends = [&blocked[0]["from"], &blocked[0]["to"]];
    assert!(
        ends == [&json!("cs3"), &json!("cx")] || ends == [&json!("cx"), &json!("cs3")],
        "{blocked}"
    );
    unchanged(&s, || async {
        let r = s
            .post(
                "/api/v1/map/edges/reopen",
                &s.operator,
                json!({"from": "cs3", "to": "cz"}),
            )
            .await;
        assert_eq!(err(&r), (422, "unknown_node", "to"));
        assert!(
            !r.body["message"].as_str().unwrap().contains("GET"),
            "{}",
            r.body
        );
    })
    .await;
    let r = s
        .post(
            "/api/v1/map/edges/reopen",
            &s.operator,
            json!({"from": "cx", "to": "Cs3"}),
        )
        .await;
    assert_eq!(r.status, 200, "{}", r.body);
    s.shutdown().await;
}

#[tokio::test]
async fn who_made_a_request_is_recorded_with_it() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    let bob = s.person("bob").await;
    let me = s.get("/api/v1/me", &ann).await.body["id"].clone();
    let bob_id = s.get("/api/v1/me", &bob).await.body["id"].clone();
    let a = s.post("/api/v1/requests", &ann, req("lab", "R204")).await;
    assert_eq!(a.body["by"], me);
    let b = s.post("/api/v1/requests", &bob, req("lab", "R101")).await;
    let o = s
        .post("/api/v1/requests", &s.operator, req("lab", "R102"))
        .await;
    assert_eq!(o.body["by"], "operator");
    // The operator's list says whose each is; a person's lists only theirs.
    let all = s.get("/api/v1/requests", &s.operator).await.body;
    let by: Vec<(&Value, &Value)> = all["requests"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| (&q["id"], &q["by"]))
        .collect();
    assert_eq!(
        by,
        vec![
            (&a.body["id"], &me),
            (&b.body["id"], &bob_id),
            (&o.body["id"], &json!("operator")),
        ]
    );
    let mine = s.get("/api/v1/requests", &ann).await.body;
    assert_eq!(mine["requests"].as_array().unwrap().len(), 1);
    assert_eq!(mine["requests"][0]["by"], me);
    s.shutdown().await;
}
