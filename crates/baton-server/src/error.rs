//! The one HTTP error type: every failure the API reports is an [`ApiError`] with a status, a
//! machine-readable `code`, the offending `field` (when one is at fault) and a message for
//! people. Handlers return `Result<_, ApiError>`; [`IntoResponse`] renders the JSON body, so the
//! mapping to status codes lives here and nowhere else.

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The codes an [`ApiError`] can carry. Clients match on these strings, so they never change
/// meaning (new ones may be added).
pub mod code {
    /// No credentials, or credentials the server does not know (401).
    pub const UNAUTHORIZED: &str = "unauthorized";
    /// Valid credentials that may not do this (403).
    pub const FORBIDDEN: &str = "forbidden";
    /// The body is not JSON (400): a syntax error, `NaN`, trailing characters. `field` is
    /// where it broke, when inside a field.
    pub const MALFORMED_JSON: &str = "malformed_json";
    /// The body is not valid UTF-8 (400).
    pub const INVALID_UTF8: &str = "invalid_utf8";
    /// A value of the wrong JSON type (400): a string for a number, an object for a list.
    pub const WRONG_TYPE: &str = "wrong_type";
    /// A field given twice in one object (400), or a query parameter given twice.
    pub const DUPLICATE_FIELD: &str = "duplicate_field";
    /// A field the route does not know (400): usually a typo.
    pub const UNKNOWN_FIELD: &str = "unknown_field";
    /// A required field is absent (400).
    pub const MISSING_FIELD: &str = "missing_field";
    /// A value of the right type but outside what the field allows (422).
    pub const INVALID_VALUE: &str = "invalid_value";
    /// A location that is not a node of the map (422).
    pub const UNKNOWN_NODE: &str = "unknown_node";
    /// A place name that matches two or more nodes without regard to case, and none exactly
    /// (422); the message names them.
    pub const AMBIGUOUS_NODE: &str = "ambiguous_node";
    /// A time window that closes before it opens (422).
    pub const INVERTED_WINDOW: &str = "inverted_window";
    /// A hard time window that has already closed (422).
    pub const PAST_WINDOW: &str = "past_window";
    /// The body is larger than the server takes (413).
    pub const BODY_TOO_LARGE: &str = "body_too_large";
    /// No such request, robot or route (404).
    pub const NOT_FOUND: &str = "not_found";
    /// The route exists but not with this method (405).
    pub const METHOD_NOT_ALLOWED: &str = "method_not_allowed";
    /// The same `Idempotency-Key` was sent with a different body (422).
    pub const IDEMPOTENCY_KEY_REUSED: &str = "idempotency_key_reused";
    /// A reported action is not (or no longer) in the robot's plan (409): the robot must treat
    /// it as not done and fetch its plan again.
    pub const ACTION_NOT_IN_PLAN: &str = "action_not_in_plan";
    /// A transfer was reported while the partner is not at the meeting point, ready (409).
    pub const PARTNER_NOT_READY: &str = "partner_not_ready";
    /// The request cannot be cancelled in its current state (409).
    pub const NOT_CANCELLABLE: &str = "not_cancellable";
    /// An id that exists already (409).
    pub const DUPLICATE_ID: &str = "duplicate_id";
    /// The robot is in a state that does not allow this (409), e.g. decommissioning a dead robot.
    pub const CONFLICT: &str = "conflict";
    /// The store could not commit; nothing was acknowledged (503). Retry with the same
    /// `Idempotency-Key`.
    pub const STORE_UNAVAILABLE: &str = "store_unavailable";
    /// The server is shutting down (503).
    pub const SHUTTING_DOWN: &str = "shutting_down";
    /// The server is starting (replaying its store) and answers nothing yet (503, with
    /// `Retry-After`): send the call again.
    pub const STARTING: &str = "starting";
    /// Too many calls with this credential (or from this address without one) (429): wait the
    /// `Retry-After` seconds.
    pub const RATE_LIMITED: &str = "rate_limited";
    /// The request body did not arrive within the body timeout (408).
    pub const BODY_TIMEOUT: &str = "body_timeout";
    /// The server has as many connections open as it serves (503): retry shortly.
    pub const TOO_MANY_CONNECTIONS: &str = "too_many_connections";
    /// A robot reported beginning an action that is in its plan but not next (409): actions
    /// are begun in plan order; fetch the plan again.
    pub const NOT_NEXT_ACTION: &str = "not_next_action";
    /// A robot reported handing over, delivering or returning an item it does not hold, or
    /// picking up one that is not waiting at its pickup (409).
    pub const NOT_HOLDING: &str = "not_holding";
    /// A robot reported being somewhere it could not have reached at its speed since its last
    /// report, or driving faster than it can (409).
    pub const UNREACHABLE: &str = "unreachable";
    /// A robot reported beginning again, at another time, an action it already reported
    /// begun (409); a retry of the same report is answered as before.
    pub const ALREADY_DONE: &str = "already_done";
    /// A zone-bound robot reported a position outside its zone (409).
    pub const OUTSIDE_ZONE: &str = "outside_zone";
    /// A robot reported driving between two nodes with no edge between them (422).
    pub const NO_SUCH_EDGE: &str = "no_such_edge";
    /// A reported time outside the window the server accepts (422): before the robot's
    /// previous report, after the server's clock, or past the horizon.
    pub const TIME_OUT_OF_RANGE: &str = "time_out_of_range";
}

/// An error as the API reports it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{status} {code} ({field}): {message}")]
pub struct ApiError {
    /// HTTP status.
    pub status: StatusCode,
    /// One of [`code`].
    pub code: &'static str,
    /// The field at fault (a JSON path such as `pickup` or `done[2].action`), empty when none.
    pub field: String,
    /// What is wrong and what to do, for people.
    pub message: String,
}

/// The JSON body of every error response.
#[derive(Clone, Debug, Serialize, Deserialize, ToSchema, PartialEq)]
pub struct ErrorBody {
    /// Machine-readable code (see docs/api.md for the list).
    pub code: String,
    /// The field at fault, or empty.
    pub field: String,
    /// What is wrong, for people.
    pub message: String,
}

impl ApiError {
    /// An error with a status, code, field and message.
    pub fn new(
        status: StatusCode,
        code: &'static str,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ApiError {
        ApiError {
            status,
            code,
            field: field.into(),
            message: message.into(),
        }
    }
    /// 401.
    pub fn unauthorized(message: impl Into<String>) -> ApiError {
        ApiError::new(
            StatusCode::UNAUTHORIZED,
            code::UNAUTHORIZED,
            "Authorization",
            message,
        )
    }
    /// 403.
    pub fn forbidden(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::FORBIDDEN, code::FORBIDDEN, "", message)
    }
    /// 404 for a thing that does not exist.
    pub fn not_found(field: impl Into<String>, message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::NOT_FOUND, code::NOT_FOUND, field, message)
    }
    /// 422 with a code.
    pub fn invalid(
        code: &'static str,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ApiError {
        ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, code, field, message)
    }
    /// 409 with a code.
    pub fn conflict(
        code: &'static str,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ApiError {
        ApiError::new(StatusCode::CONFLICT, code, field, message)
    }
    /// 503: the store failed, nothing was acknowledged.
    pub fn store(message: impl Into<String>) -> ApiError {
        ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            code::STORE_UNAVAILABLE,
            "",
            message,
        )
    }
    /// The body this error renders to.
    pub fn body(&self) -> ErrorBody {
        ErrorBody {
            code: self.code.to_string(),
            field: self.field.clone(),
            message: self.message.clone(),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.status, Json(self.body())).into_response()
    }
}
