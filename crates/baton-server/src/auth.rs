//! Access control: bearer tokens, stored as SHA-256 hashes, checked before any body is read.
//!
//! Three roles: the **operator** (one token, made when the store is created), **people** (an API
//! key each; a person sees and cancels only their own requests) and **robots** (a token each; a
//! robot reports and reads only its own plan). The middleware [`authenticate`] resolves the
//! `Authorization: Bearer …` header into a [`Caller`] for every route but the public ones, and
//! answers 401 itself; handlers then check the role (403) before they parse the body. Secrets are
//! never logged: only their hashes are stored and compared.

use crate::error::ApiError;
use axum::extract::{FromRequestParts, Request, State};
use axum::http::request::Parts;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use rand::RngCore;
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::sync::{Arc, RwLock};

/// Who is calling.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Caller {
    /// The operator.
    Operator,
    /// A person, by id.
    Person(String),
    /// A robot, by id.
    Robot(String),
}

impl Caller {
    /// The role word stored beside a credential.
    pub fn role(&self) -> &'static str {
        match self {
            Caller::Operator => "operator",
            Caller::Person(_) => "person",
            Caller::Robot(_) => "robot",
        }
    }
    /// Person or robot id; empty for the operator.
    pub fn subject(&self) -> &str {
        match self {
            Caller::Operator => "",
            Caller::Person(s) | Caller::Robot(s) => s,
        }
    }
    /// From a stored role and subject.
    pub fn from_row(role: &str, subject: &str) -> Option<Caller> {
        match role {
            "operator" => Some(Caller::Operator),
            "person" => Some(Caller::Person(subject.to_string())),
            "robot" => Some(Caller::Robot(subject.to_string())),
            _ => None,
        }
    }
    /// 403 unless the operator.
    pub fn operator(&self) -> Result<(), ApiError> {
        match self {
            Caller::Operator => Ok(()),
            _ => Err(ApiError::forbidden("only the operator may do this")),
        }
    }
    /// 403 unless this robot (or the operator, when `operator_too`).
    pub fn robot(&self, id: &str, operator_too: bool) -> Result<(), ApiError> {
        match self {
            Caller::Robot(r) if r == id => Ok(()),
            Caller::Operator if operator_too => Ok(()),
            Caller::Robot(r) => Err(ApiError::forbidden(format!(
                "robot {r} may not act for robot {id}"
            ))),
            _ => Err(ApiError::forbidden("only the robot itself may do this")),
        }
    }
}

/// SHA-256 of a secret, hex.
pub fn hash_secret(secret: &str) -> String {
    let digest = Sha256::digest(secret.as_bytes());
    hex(&digest)
}

/// Lower-case hex of bytes.
pub fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        s.push(DIGITS[usize::from(b >> 4)] as char);
        s.push(DIGITS[usize::from(b & 15)] as char);
    }
    s
}

/// A fresh random secret with a prefix naming its role (`op_`, `pk_`, `rt_`), 192 bits.
pub fn new_secret(prefix: &str) -> String {
    let mut bytes = [0u8; 24];
    rand::thread_rng().fill_bytes(&mut bytes);
    format!("{prefix}{}", hex(&bytes))
}

/// The credentials in force: hash → caller. Shared by the engine (which adds to it after a
/// commit) and the middleware (which only reads).
#[derive(Clone, Debug, Default)]
pub struct Credentials {
    inner: Arc<RwLock<HashMap<String, Caller>>>,
}

impl Credentials {
    /// Adds a credential by its hash.
    pub fn insert(&self, hash: String, caller: Caller) {
        if let Ok(mut m) = self.inner.write() {
            m.insert(hash, caller);
        }
    }
    /// The caller a secret belongs to.
    pub fn lookup(&self, secret: &str) -> Option<Caller> {
        let h = hash_secret(secret);
        self.inner.read().ok()?.get(&h).cloned()
    }
}

/// The bearer token of a request, if any.
fn bearer(parts: &axum::http::HeaderMap) -> Option<&str> {
    let v = parts
        .get(axum::http::header::AUTHORIZATION)?
        .to_str()
        .ok()?;
    let (scheme, token) = v.split_once(' ')?;
    scheme
        .eq_ignore_ascii_case("bearer")
        .then_some(token.trim())
}

/// Middleware: resolves the caller or answers 401, before the handler (and so before the body).
pub async fn authenticate(
    State(creds): State<Credentials>,
    mut req: Request,
    next: Next,
) -> Response {
    let caller = match bearer(req.headers()) {
        None => {
            return ApiError::unauthorized(
                "missing credentials: send `Authorization: Bearer <token or key>`",
            )
            .into_response()
        }
        Some(tok) => match creds.lookup(tok) {
            Some(c) => c,
            None => return ApiError::unauthorized("unknown token or key").into_response(),
        },
    };
    req.extensions_mut().insert(caller);
    next.run(req).await
}

impl<S: Send + Sync> FromRequestParts<S> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Self::Rejection> {
        parts
            .extensions
            .get::<Caller>()
            .cloned()
            .ok_or_else(|| ApiError::unauthorized("missing credentials"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn secrets_are_found_by_hash_only() {
        let c = Credentials::default();
        let s = new_secret("pk_");
        assert!(s.starts_with("pk_") && s.len() == 3 + 48);
        c.insert(hash_secret(&s), Caller::Person("p1".into()));
        assert_eq!(c.lookup(&s), Some(Caller::Person("p1".into())));
        assert_eq!(c.lookup("pk_wrong"), None);
        assert_ne!(hash_secret(&s), s);
    }

    #[test]
    fn robots_act_only_for_themselves() {
        let r = Caller::Robot("r1".into());
        assert!(r.robot("r1", false).is_ok());
        assert_eq!(r.robot("r2", false).unwrap_err().status, 403);
        assert!(Caller::Operator.robot("r2", true).is_ok());
        assert!(Caller::Operator.robot("r2", false).is_err());
        assert!(Caller::Person("p".into()).operator().is_err());
    }
}
