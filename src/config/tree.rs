//! A TOML document as a tree in which every key and value keeps its byte span, so that every
//! configuration error can name the key and the line.

use std::ops::Range;

use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use toml::Spanned;

/// A value and where it is in the text.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    pub span: Range<usize>,
    pub kind: Kind,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    Int(i64),
    Float(f64),
    Str(String),
    Bool(bool),
    Array(Vec<Node>),
    /// Keys in the order written, each with its span.
    Table(Vec<(Spanned<String>, Node)>),
}

impl Kind {
    /// What the user wrote, in words, for "expected ..., found ..." messages.
    pub fn describe(&self) -> &'static str {
        match self {
            Kind::Int(_) => "an integer",
            Kind::Float(_) => "a number",
            Kind::Str(_) => "a string",
            Kind::Bool(_) => "a boolean",
            Kind::Array(_) => "an array",
            Kind::Table(_) => "a table",
        }
    }
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = Spanned::<Kind>::deserialize(d)?;
        Ok(Node {
            span: s.span(),
            kind: s.into_inner(),
        })
    }
}

impl<'de> Deserialize<'de> for Kind {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(KindVisitor)
    }
}

struct KindVisitor;

/// The key under which toml hands a datetime to a visitor (it cannot be spanned, so a date
/// fails the parse; no key of the schema takes one).
const DATETIME_KEY: &str = "$__toml_private_datetime";

impl<'de> Visitor<'de> for KindVisitor {
    type Value = Kind;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a TOML value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Kind, E> {
        Ok(Kind::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Kind, E> {
        Ok(Kind::Int(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Kind, E> {
        Ok(Kind::Float(v as f64))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Kind, E> {
        Ok(Kind::Float(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<Kind, E> {
        Ok(Kind::Str(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> Result<Kind, E> {
        Ok(Kind::Str(v))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Kind, A::Error> {
        let mut out = Vec::new();
        while let Some(n) = seq.next_element::<Node>()? {
            out.push(n);
        }
        Ok(Kind::Array(out))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Kind, A::Error> {
        let mut out = Vec::new();
        while let Some(key) = map.next_key::<Spanned<String>>()? {
            let value = map.next_value::<Node>()?;
            out.push((key, value));
        }
        Ok(Kind::Table(out))
    }
}

/// Parses a document; a syntax error comes back with its message and byte offset.
pub fn parse(text: &str) -> Result<Node, (String, usize)> {
    toml::from_str::<Node>(text).map_err(|e| {
        let at = e.span().map(|s| s.start).unwrap_or(0);
        let msg = e.message().trim();
        if msg.contains(DATETIME_KEY) {
            (
                "a date is not a valid value in a configuration".to_string(),
                at,
            )
        } else {
            (msg.to_string(), at)
        }
    })
}

/// The 1-based line of a byte offset.
pub fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_spans_of_nested_keys_and_values() {
        let text = "[a]\nx = 1.5\n\n[b]\ny = { dist = \"uniform\", lo = 1, hi = 2 }\nz = [[1, 2], [3, 4]]\n";
        let root = parse(text).unwrap();
        let Kind::Table(top) = &root.kind else {
            panic!()
        };
        let Kind::Table(b) = &top[1].1.kind else {
            panic!()
        };
        let (k, y) = &b[0];
        assert_eq!(k.get_ref(), "y");
        assert_eq!(line_of(text, k.span().start), 5);
        let Kind::Table(inner) = &y.kind else {
            panic!()
        };
        assert_eq!(inner[1].1.kind, Kind::Int(1));
        assert_eq!(&text[inner[1].1.span.clone()], "1");
        let Kind::Array(z) = &b[1].1.kind else {
            panic!()
        };
        assert_eq!(&text[z[1].span.clone()], "[3, 4]");
        let (msg, at) = parse("[a]\nx = 1\nd = 1979-05-27\n").unwrap_err();
        assert!(msg.contains("date"), "{msg}");
        assert_eq!(line_of("[a]\nx = 1\nd = 1979-05-27\n", at), 3);
    }

    #[test]
    fn syntax_errors_carry_their_offset() {
        let text = "[a]\nx = = 1\n";
        let (msg, at) = parse(text).unwrap_err();
        assert!(!msg.is_empty());
        assert_eq!(line_of(text, at), 2);
    }
}
