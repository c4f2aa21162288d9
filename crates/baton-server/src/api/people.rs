//! People: make, read, list and cancel requests. A person sees and cancels only their own; the
//! operator sees and cancels all (and may make requests, as the person `operator`).

use super::input::{Path, Query};
use super::{read_json, AppState};
use crate::auth::{hash_secret, Caller};
use crate::core::DEFAULT_WINDOW;
use crate::error::{code, ApiError, ErrorBody};
use crate::ops::{ItemSpec, Op};
use crate::store::AnswerRow;
use crate::wire::{NewRequest, RequestList, RequestStatus, RequestStory, RequestView, Window};
use axum::body::Body;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Deserialize;

fn person_of(caller: &Caller) -> Result<String, ApiError> {
    match caller {
        Caller::Person(p) => Ok(p.clone()),
        Caller::Operator => Ok("operator".to_string()),
        Caller::Robot(_) => Err(ApiError::forbidden("robots do not make requests")),
    }
}

fn idempotency_key(h: &HeaderMap) -> Result<Option<String>, ApiError> {
    let Some(v) = h.get("idempotency-key") else {
        return Ok(None);
    };
    let bad = || {
        ApiError::invalid(
            code::INVALID_VALUE,
            "Idempotency-Key",
            "`Idempotency-Key` must be 1 to 200 visible ASCII characters",
        )
    };
    let s = v.to_str().map_err(|_| bad())?;
    if s.is_empty() || s.len() > 200 || !s.bytes().all(|b| b.is_ascii_graphic()) {
        return Err(bad());
    }
    Ok(Some(s.to_string()))
}

/// What an `Idempotency-Key` is compared by: the parsed request, not its bytes, so the same
/// JSON with other whitespace, key order or number spelling (`600` or `600.0`) is the same
/// request. Stored answers carry [`PARSED`]-prefixed hashes of the canonical form (the parsed
/// [`NewRequest`] written back by serde_json, `size` filled with its default); answers stored
/// by versions before it carry the hash of the raw body, still honoured for a byte-identical
/// retry.
struct RequestHashes {
    /// `v2:` and the hash of the canonical form.
    parsed: String,
    /// Hash of the raw body, as older versions stored it.
    raw: String,
}

/// Prefix of a canonical-form request hash.
const PARSED: &str = "v2:";

impl RequestHashes {
    fn of(req: &NewRequest, raw: &[u8]) -> RequestHashes {
        let canonical = NewRequest {
            size: Some(req.size.unwrap_or(1)),
            ..req.clone()
        };
        let text = serde_json::to_string(&canonical).unwrap_or_default();
        RequestHashes {
            parsed: format!("{PARSED}{}", hash_secret(&text)),
            raw: hash_secret(&String::from_utf8_lossy(raw)),
        }
    }

    /// Whether a stored hash is of this request.
    fn matches(&self, stored: &str) -> bool {
        if stored.starts_with(PARSED) {
            stored == self.parsed
        } else {
            stored == self.raw
        }
    }
}

fn json_response(status: u16, body: String, replayed: bool) -> Response {
    let mut resp = (
        StatusCode::from_u16(status).unwrap_or(StatusCode::OK),
        [(axum::http::header::CONTENT_TYPE, "application/json")],
        body,
    )
        .into_response();
    if replayed {
        resp.headers_mut()
            .insert("idempotent-replayed", HeaderValue::from_static("true"));
    }
    resp
}

/// Make a request. Answered at once: 201 when accepted (with the robots and planned times), 200
/// when rejected (with the reason). With an `Idempotency-Key`, a retry gets the same answer.
#[utoipa::path(
    post, path = "/api/v1/requests", tag = "people",
    request_body = NewRequest,
    params(("Idempotency-Key" = Option<String>, Header, description = "Makes retries safe: the same key (per person) gets the same answer, across restarts.")),
    responses(
        (status = 201, description = "Accepted", body = RequestView),
        (status = 200, description = "Rejected (see `reason`)", body = RequestView),
        (status = 400, description = "Malformed body", body = ErrorBody),
        (status = 401, description = "No or unknown credentials", body = ErrorBody),
        (status = 403, description = "Not a person or the operator", body = ErrorBody),
        (status = 413, description = "Body too large", body = ErrorBody),
        (status = 422, description = "Invalid request (unknown node, inverted or past window, size, reused key)", body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn post_request(
    State(s): State<AppState>,
    caller: Caller,
    headers: HeaderMap,
    body: Body,
) -> Result<Response, ApiError> {
    let person = person_of(&caller)?;
    let key = idempotency_key(&headers)?;
    let (req, raw): (NewRequest, Vec<u8>) = read_json(body).await?;
    let (status, json, replayed) = s
        .engine
        .run(move |ctx| {
            // Place names as typed: exact, else the one name equal without regard to case
            // ("Lab" is lab). The request (and its idempotency hash) keeps the map's spelling.
            let req = NewRequest {
                pickup: ctx.core.place("pickup", &req.pickup)?,
                dropoff: ctx.core.place("dropoff", &req.dropoff)?,
                ..req
            };
            let hashes = RequestHashes::of(&req, &raw);
            let body_hash = hashes.parsed.clone();
            if let Some(k) = &key {
                if let Some(a) = ctx.answer(&person, k) {
                    if !hashes.matches(&a.body_hash) {
                        return Err(ApiError::invalid(
                            code::IDEMPOTENCY_KEY_REUSED,
                            "Idempotency-Key",
                            "this key was used for a different request; use a new key",
                        ));
                    }
                    return Ok((a.status, a.answer.clone(), true));
                }
            }
            let now = ctx.now();
            let earliest = req.earliest.unwrap_or(now);
            let spec = ItemSpec {
                pickup: req.pickup,
                dropoff: req.dropoff,
                earliest,
                latest: req.latest.unwrap_or(earliest + DEFAULT_WINDOW),
                hard: req.window == Window::Hard,
                size: req.size.unwrap_or(1),
            };
            ctx.core.admit_request(now, &spec)?;
            let applied = ctx.apply(Op::Request {
                person: person.clone(),
                key: key.clone(),
                body_hash: body_hash.clone(),
                spec,
            })?;
            let m = applied.item.ok_or_else(|| {
                ApiError::invalid(code::INVALID_VALUE, "", "the planner refused the request")
            })?;
            let view = ctx.core.answer(m).clone();
            let status = if view.accepted { 201 } else { 200 };
            let json = serde_json::to_string(&view).unwrap_or_default();
            if let Some(k) = key {
                let row = AnswerRow {
                    person,
                    key: k,
                    body_hash,
                    status,
                    answer: json.clone(),
                };
                ctx.keep_answer(row, &view.id)?;
            }
            Ok((status, json, false))
        })
        .await?;
    Ok(json_response(status, json, replayed))
}

fn may_see(caller: &Caller, owner: &str) -> Result<(), ApiError> {
    match caller {
        Caller::Operator => Ok(()),
        Caller::Person(p) if p == owner => Ok(()),
        Caller::Person(_) => Err(ApiError::forbidden("this request is someone else's")),
        Caller::Robot(_) => Err(ApiError::forbidden("robots do not read requests")),
    }
}

/// One request, as it stands now.
#[utoipa::path(
    get, path = "/api/v1/requests/{id}", tag = "people",
    params(("id" = String, Path, description = "Request id")),
    responses(
        (status = 200, body = RequestView),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody), (status = 404, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn get_request(
    State(s): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<RequestView>, ApiError> {
    s.engine
        .run(move |ctx| {
            let m = ctx
                .core
                .item_index(&id)
                .ok_or_else(|| ApiError::not_found("id", format!("no request {id:?}")))?;
            may_see(&caller, ctx.core.owner(m))?;
            Ok(Json(ctx.core.request_view(m)))
        })
        .await
}

/// One request and its story: every event that named it, oldest first, each with where its
/// robot was and the step in words (times are server seconds; say them in the reader's zone).
#[utoipa::path(
    get, path = "/api/v1/requests/{id}/story", tag = "people",
    params(("id" = String, Path, description = "Request id")),
    responses(
        (status = 200, body = RequestStory),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody), (status = 404, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn get_story(
    State(s): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<RequestStory>, ApiError> {
    s.engine
        .run(move |ctx| {
            let m = ctx
                .core
                .item_index(&id)
                .ok_or_else(|| ApiError::not_found("id", format!("no request {id:?}")))?;
            may_see(&caller, ctx.core.owner(m))?;
            Ok(Json(ctx.core.story(m)))
        })
        .await
}

/// Query of the request list.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ListQuery {
    /// Comma-separated statuses (`planned`, `picked_up`, `delivered`, `rejected`, `returning`,
    /// `cancelled`, `lost`, or `live` for the first three of a request's life).
    pub status: Option<String>,
}

/// The caller's requests (the operator: everyone's), oldest first.
#[utoipa::path(
    get, path = "/api/v1/requests", tag = "people",
    params(ListQuery),
    responses(
        (status = 200, body = RequestList),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody), (status = 422, body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn list_requests(
    State(s): State<AppState>,
    caller: Caller,
    Query(q): Query<ListQuery>,
) -> Result<Json<RequestList>, ApiError> {
    let person = match &caller {
        Caller::Operator => None,
        other => Some(person_of(other)?),
    };
    let statuses = match q.status.as_deref() {
        None | Some("") => None,
        Some(list) => {
            let mut out = Vec::new();
            for w in list.split(',').map(str::trim) {
                if w == "live" {
                    out.extend(RequestStatus::ALL.iter().filter(|s| s.is_live()));
                    continue;
                }
                let st = RequestStatus::ALL
                    .iter()
                    .find(|s| s.word() == w)
                    .ok_or_else(|| {
                        ApiError::invalid(
                            code::INVALID_VALUE,
                            "status",
                            format!("unknown status {w:?}"),
                        )
                    })?;
                out.push(*st);
            }
            Some(out)
        }
    };
    s.engine
        .run(move |ctx| {
            Ok(Json(RequestList {
                requests: ctx.core.requests(person.as_deref(), statuses.as_deref()),
            }))
        })
        .await
}

/// Cancel a request. An item already aboard is taken back to its pickup (status `returning`).
#[utoipa::path(
    delete, path = "/api/v1/requests/{id}", tag = "people",
    params(("id" = String, Path, description = "Request id")),
    responses(
        (status = 200, body = RequestView),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody), (status = 404, body = ErrorBody),
        (status = 409, description = "Already delivered, cancelled, rejected or lost", body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn cancel_request(
    State(s): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<RequestView>, ApiError> {
    s.engine
        .run(move |ctx| {
            let m = ctx
                .core
                .item_index(&id)
                .ok_or_else(|| ApiError::not_found("id", format!("no request {id:?}")))?;
            may_see(&caller, ctx.core.owner(m))?;
            ctx.apply(Op::Cancel { item: id })?;
            Ok(Json(ctx.core.request_view(m)))
        })
        .await
}
