//! The official VDA 5050 2.0.0 JSON schemas, embedded, and a validator for each topic.
//!
//! The six files in `schemas/` are verbatim copies of the official ones (see
//! `schemas/README.md` for their source, licence and quirks). They are compiled once, as JSON
//! Schema draft 2020-12 with `format` checked (so a `timestamp` must be an RFC 3339
//! `date-time`, as the independent vehicle implementation also checks).
//!
//! The official schemas are looser than they look, and `schemas/README.md` says where: the
//! factsheet schema constrains only the presence of its required top-level fields, and the
//! instantActions schema leaves the `instantActions` list that Baton sends unconstrained.

use crate::messages::Topic;
use jsonschema::Validator;
use serde_json::Value;

/// The official `order.schema`.
pub const ORDER: &str = include_str!("../schemas/order.schema");
/// The official `instantActions.schema`.
pub const INSTANT_ACTIONS: &str = include_str!("../schemas/instantActions.schema");
/// The official `state.schema`.
pub const STATE: &str = include_str!("../schemas/state.schema");
/// The official `visualization.schema`.
pub const VISUALIZATION: &str = include_str!("../schemas/visualization.schema");
/// The official `connection.schema`.
pub const CONNECTION: &str = include_str!("../schemas/connection.schema");
/// The official factsheet schema (its file is `factsheet.json`, not `.schema`).
pub const FACTSHEET: &str = include_str!("../schemas/factsheet.json");

/// The source text of a topic's official schema.
pub fn source(t: Topic) -> &'static str {
    match t {
        Topic::Order => ORDER,
        Topic::InstantActions => INSTANT_ACTIONS,
        Topic::State => STATE,
        Topic::Visualization => VISUALIZATION,
        Topic::Connection => CONNECTION,
        Topic::Factsheet => FACTSHEET,
    }
}

/// The compiled validators of the six official schemas, one per [`Topic`].
///
/// Compiling takes a few milliseconds: make one and share it (it is `Send + Sync`).
pub struct Schemas {
    /// In the order of [`Topic::ALL`].
    validators: Vec<Validator>,
}

impl Schemas {
    /// Compiles the embedded schemas.
    ///
    /// # Panics
    /// If an embedded schema is not JSON or does not compile: a defect of the build, not of
    /// any input (the crate's tests compile them all).
    pub fn new() -> Schemas {
        let validators = Topic::ALL
            .iter()
            .map(|&t| {
                let schema: Value = serde_json::from_str(source(t)).unwrap_or_else(|e| {
                    panic!(
                        "the embedded VDA 5050 schema of `{}` is not JSON: {e}",
                        t.name()
                    )
                });
                jsonschema::options()
                    .with_draft(jsonschema::Draft::Draft202012)
                    .should_validate_formats(true)
                    .build(&schema)
                    .unwrap_or_else(|e| {
                        panic!(
                            "the embedded VDA 5050 schema of `{}` does not compile: {e}",
                            t.name()
                        )
                    })
            })
            .collect();
        Schemas { validators }
    }

    fn validator(&self, t: Topic) -> &Validator {
        let i = Topic::ALL
            .iter()
            .position(|&u| u == t)
            .expect("Topic::ALL lists every topic");
        &self.validators[i]
    }

    /// Validates a message's JSON against its topic's official schema.
    ///
    /// `Err` holds one line per violation: the JSON pointer of the offending value (`(root)`
    /// for the message itself, whose missing required fields are reported there by name) and
    /// the reason, e.g. `/nodes/0: "released" is a required property`.
    pub fn validate(&self, t: Topic, v: &Value) -> Result<(), Vec<String>> {
        let validator = self.validator(t);
        if validator.is_valid(v) {
            return Ok(());
        }
        let errors: Vec<String> = validator
            .iter_errors(v)
            .map(|e| {
                let pointer = e.instance_path().to_string();
                let at = if pointer.is_empty() {
                    "(root)"
                } else {
                    pointer.as_str()
                };
                format!("{at}: {e}")
            })
            .collect();
        if errors.is_empty() {
            // is_valid and iter_errors disagree only if the library does; never hide a failure.
            Err(vec![format!(
                "(root): not valid against the {} schema",
                t.name()
            )])
        } else {
            Err(errors)
        }
    }

    /// Whether a message's JSON is valid against its topic's official schema.
    pub fn is_valid(&self, t: Topic, v: &Value) -> bool {
        self.validator(t).is_valid(v)
    }
}

impl Default for Schemas {
    fn default() -> Self {
        Schemas::new()
    }
}

impl std::fmt::Debug for Schemas {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Schemas")
            .field("topics", &Topic::ALL)
            .finish()
    }
}
