//! YAML text to a small tree whose every node knows its line, so the navigation-graph reader can
//! name the line and the path of each problem.
//!
//! Built on the event parser of `yaml-rust2` (pure Rust, maintained, YAML 1.2): its ready-made
//! tree drops the positions, so [`parse`] assembles its own from the marked events. Plain
//! scalars stay text here; [`Node::number`] and [`Node::boolean`] read them as the YAML 1.2 core
//! schema does. Anchors and aliases are resolved (an alias copies the anchored node).

use std::collections::HashMap;
use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::{Marker, TScalarStyle};

/// One YAML node and the 1-based line it starts on.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Where the node starts (1-based).
    pub line: usize,
    /// What it holds.
    pub value: Value,
}

/// The value of a [`Node`].
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A scalar as written; `quoted` is true for `'…'` and `"…"` (always a string).
    Scalar {
        /// The text.
        text: String,
        /// Quoted or block style: never a number, boolean or null.
        quoted: bool,
    },
    /// A sequence.
    Seq(Vec<Node>),
    /// A mapping with its keys as text, in file order.
    Map(Vec<(String, Node)>),
}

impl Node {
    /// The value under `key`, when this is a mapping that has it.
    pub fn get(&self, key: &str) -> Option<&Node> {
        match &self.value {
            Value::Map(entries) => entries.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }
    /// The entries, when this is a mapping.
    pub fn entries(&self) -> Option<&[(String, Node)]> {
        match &self.value {
            Value::Map(entries) => Some(entries),
            _ => None,
        }
    }
    /// The elements, when this is a sequence.
    pub fn items(&self) -> Option<&[Node]> {
        match &self.value {
            Value::Seq(items) => Some(items),
            _ => None,
        }
    }
    /// The text, when this is a scalar that is not null (`~`, `null` or empty, unquoted).
    pub fn text(&self) -> Option<&str> {
        match &self.value {
            Value::Scalar { text, quoted } if *quoted || !is_null(text) => Some(text),
            _ => None,
        }
    }
    /// True when this is a null scalar.
    pub fn is_null(&self) -> bool {
        matches!(&self.value, Value::Scalar { text, quoted: false } if is_null(text))
    }
    /// A finite number, when this is an unquoted numeric scalar.
    pub fn number(&self) -> Option<f64> {
        match &self.value {
            Value::Scalar {
                text,
                quoted: false,
            } => {
                let x: f64 = text.trim_start_matches('+').parse().ok()?;
                x.is_finite().then_some(x)
            }
            _ => None,
        }
    }
    /// A boolean, when this is an unquoted `true` or `false` (any case, as YAML 1.2 allows).
    pub fn boolean(&self) -> Option<bool> {
        match &self.value {
            Value::Scalar {
                text,
                quoted: false,
            } => match text.as_str() {
                "true" | "True" | "TRUE" => Some(true),
                "false" | "False" | "FALSE" => Some(false),
                _ => None,
            },
            _ => None,
        }
    }
    /// What kind of node this is, for messages ("a mapping", "the number 3").
    pub fn describe(&self) -> String {
        match &self.value {
            Value::Seq(_) => "a sequence".into(),
            Value::Map(_) => "a mapping".into(),
            Value::Scalar { .. } if self.is_null() => "nothing (null)".into(),
            Value::Scalar { text, .. } => format!("\"{text}\""),
        }
    }
}

fn is_null(text: &str) -> bool {
    matches!(text, "" | "~" | "null" | "Null" | "NULL")
}

/// A YAML syntax error: its line and what the parser says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SyntaxError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// The parser's words.
    pub message: String,
}

/// Parses the first document of `text` (`None` for an empty text).
pub fn parse(text: &str) -> Result<Option<Node>, SyntaxError> {
    let mut b = Builder::default();
    let mut parser = Parser::new_from_str(text);
    parser.load(&mut b, false).map_err(|e| SyntaxError {
        line: e.marker().line(),
        column: e.marker().col() + 1,
        message: e.info().to_string(),
    })?;
    Ok(b.done)
}

/// Assembles nodes from the parser's events: a stack of open collections.
#[derive(Default)]
struct Builder {
    stack: Vec<Open>,
    anchors: HashMap<usize, Node>,
    done: Option<Node>,
}

/// A collection being read: its node, its anchor, and for a mapping the key waiting for a value.
struct Open {
    node: Node,
    anchor: usize,
    key: Option<String>,
}

impl Builder {
    /// Adds a finished node to the collection open at the top (or makes it the document).
    fn finish(&mut self, node: Node, anchor: usize) {
        if anchor > 0 {
            self.anchors.insert(anchor, node.clone());
        }
        let Some(top) = self.stack.last_mut() else {
            self.done.get_or_insert(node);
            return;
        };
        match &mut top.node.value {
            Value::Seq(items) => items.push(node),
            Value::Map(entries) => match top.key.take() {
                Some(k) => entries.push((k, node)),
                // A key: scalars by their text, collections (rare in practice) as written.
                None => top.key = Some(key_text(&node)),
            },
            Value::Scalar { .. } => {}
        }
    }

    fn open(&mut self, value: Value, anchor: usize, line: usize) {
        let node = Node { line, value };
        self.stack.push(Open {
            node,
            anchor,
            key: None,
        });
    }

    fn close(&mut self) {
        if let Some(o) = self.stack.pop() {
            self.finish(o.node, o.anchor);
        }
    }
}

fn key_text(node: &Node) -> String {
    match &node.value {
        Value::Scalar { text, .. } => text.clone(),
        _ => node.describe(),
    }
}

impl MarkedEventReceiver for Builder {
    fn on_event(&mut self, ev: Event, mark: Marker) {
        let line = mark.line();
        match ev {
            Event::Scalar(text, style, anchor, _) => {
                let quoted = style != TScalarStyle::Plain;
                let node = Node {
                    line,
                    value: Value::Scalar { text, quoted },
                };
                self.finish(node, anchor);
            }
            Event::SequenceStart(anchor, _) => self.open(Value::Seq(Vec::new()), anchor, line),
            Event::MappingStart(anchor, _) => self.open(Value::Map(Vec::new()), anchor, line),
            Event::SequenceEnd | Event::MappingEnd => self.close(),
            Event::Alias(id) => {
                let node = self.anchors.get(&id).cloned().unwrap_or(Node {
                    line,
                    value: Value::Scalar {
                        text: String::new(),
                        quoted: false,
                    },
                });
                self.finish(Node { line, ..node }, 0);
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodes_know_their_lines_and_types() {
        let text = "a: 1\nb:\n  - [2.5, x, {name: ''}]\n  - true\nc: ~\n";
        let root = parse(text).unwrap().unwrap();
        assert_eq!(root.get("a").unwrap().number(), Some(1.0));
        let b = root.get("b").unwrap().items().unwrap();
        assert_eq!(b[0].line, 3);
        assert_eq!(b[1].line, 4);
        assert_eq!(b[1].boolean(), Some(true));
        let v = b[0].items().unwrap();
        assert_eq!(v[0].number(), Some(2.5));
        assert_eq!(v[1].number(), None);
        assert_eq!(v[2].get("name").unwrap().text(), Some(""));
        assert!(root.get("c").unwrap().is_null());
        assert_eq!(parse("").unwrap(), None);
    }

    #[test]
    fn aliases_copy_and_errors_have_lines() {
        let root = parse("x: &p {k: 3}\ny: *p\n").unwrap().unwrap();
        assert_eq!(root.get("y").unwrap().get("k").unwrap().number(), Some(3.0));
        let e = parse("a: [1, 2\nb: 3\n").unwrap_err();
        assert!(e.line >= 1, "{e:?}");
        assert!(!e.message.is_empty());
    }
}
