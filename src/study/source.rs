//! Input files and the errors that point into them.
//!
//! Every rejection of an input names the file, the line, the key and what would be valid. The
//! file layer parses the text a second time into a spanned document to turn a [`KeyPath`] into a
//! line number, and to turn the span of a deserialisation error into the key it belongs to.

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::keypath::{KeyPath, Seg};

/// An input that cannot be used. Its display is one line: `file:line: key `k`: message`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: key `{key}`: {message}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct InputError {
    pub file: PathBuf,
    /// 1-based line, where the key (or the table it is missing from) is found.
    pub line: Option<usize>,
    pub key: KeyPath,
    pub message: String,
}

/// A file that cannot be read at all. The message carries the system's reason, so the error
/// has no source of its own: a chain printed with its causes says the reason once.
#[derive(Debug, thiserror::Error)]
#[error("cannot read {}: {io}", file.display())]
pub struct ReadError {
    pub file: PathBuf,
    pub io: std::io::Error,
}

/// A TOML document kept with its text, for locating keys.
#[derive(Debug, Clone)]
pub struct Source {
    pub path: PathBuf,
    pub text: String,
}

impl Source {
    /// Reads a file. The path is kept as given, for messages.
    pub fn read(path: &Path) -> Result<Self, ReadError> {
        let text = std::fs::read_to_string(path).map_err(|io| ReadError {
            file: path.to_owned(),
            io,
        })?;
        Ok(Self {
            path: path.to_owned(),
            text,
        })
    }

    /// A source from text, for tests and for documents that are not files.
    pub fn from_text(path: impl Into<PathBuf>, text: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            text: text.into(),
        }
    }

    /// Deserialises the document, turning a TOML or serde error into an [`InputError`] that
    /// names the key.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T, InputError> {
        toml::from_str(&self.text).map_err(|e| self.deserialize_error(&e))
    }

    /// [`Source::parse`] of a file meant to be of kind `expected` (`"study"`, `"calibration"`):
    /// a file that fails to parse and reads as another kind (its top-level keys say so) has
    /// that said after the parser's message, with the command that reads it.
    pub fn parse_as<T: DeserializeOwned>(&self, expected: &str) -> Result<T, InputError> {
        self.parse().map_err(|mut e| {
            let top = |key: &str| {
                self.text.lines().any(|l| {
                    l.strip_prefix(key)
                        .is_some_and(|r| r.trim_start().starts_with('='))
                })
            };
            let kind = if top("vehicles") {
                Some(("study", "`speedbump study` (or `check`) reads it"))
            } else if top("vehicle") {
                Some(("calibration", "`speedbump calibrate` reads it"))
            } else if self.text.lines().any(|l| l.trim() == "[[axle]]") {
                Some((
                    "vehicle",
                    "`speedbump modes` reads it, and a study names it in `vehicles`",
                ))
            } else {
                None
            };
            if let Some((kind, command)) = kind.filter(|(k, _)| *k != expected) {
                e.message = format!(
                    "{}; this reads as a {kind} file, not a {expected} file: {command}",
                    e.message
                );
            }
            e
        })
    }

    fn deserialize_error(&self, e: &toml::de::Error) -> InputError {
        let mut message = e.message().trim().to_owned();
        if message.contains("untagged enum RawValues") {
            message = "expected a number, a list of numbers, or a range \
                       `{ from = .., to = .., step = .. }` / `{ from = .., to = .., n = .. }`"
                .into();
        }
        // serde names a missing or unknown field only in its message; the span is the table's
        // (empty for the document itself, whose missing field is then the key alone).
        let field = ["missing field `", "unknown field `"]
            .iter()
            .find_map(|prefix| {
                message
                    .strip_prefix(prefix)
                    .and_then(|rest| rest.split('`').next())
            });
        let (mut key, line) = match e.span() {
            Some(span) if span.is_empty() && field.is_some() => {
                (KeyPath::root(), Some(self.line_of(span.start)))
            }
            Some(span) => {
                let key = DeTable::parse(&self.text)
                    .map(|doc| key_at(doc.get_ref(), &span, KeyPath::root()))
                    .unwrap_or_default();
                (key, Some(self.line_of(span.start)))
            }
            None => (KeyPath::root(), None),
        };
        if key.0.is_empty()
            && field.is_none()
            && let Some(line) = line
        {
            key = self.nearest_key(line);
        }
        if let Some(name) = field
            && key.last_key() != Some(name)
        {
            key = key.key(name);
        }
        InputError {
            file: self.path.clone(),
            line,
            key,
            message,
        }
    }

    /// For a document that does not parse: the key written on `line`, else the nearest one
    /// above it (a table header counts), else the first one below.
    fn nearest_key(&self, line: usize) -> KeyPath {
        let key_on = |text: &str| -> Option<String> {
            let t = text.trim();
            if t.starts_with('#') || t.is_empty() {
                return None;
            }
            if let Some(h) = t.strip_prefix('[') {
                let h = h.trim_start_matches('[');
                let end = h.find(']')?;
                return Some(h[..end].trim().to_owned()).filter(|k| !k.is_empty());
            }
            // `key = value`, or a key left without its value.
            let end = t.find('=').unwrap_or(t.len());
            let k = t[..end].trim();
            let bare = k
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.\"' ".contains(c));
            Some(k.to_owned()).filter(|k| !k.is_empty() && bare)
        };
        let lines: Vec<&str> = self.text.lines().collect();
        let at = line.saturating_sub(1).min(lines.len().saturating_sub(1));
        let found = lines
            .get(..=at)
            .into_iter()
            .flatten()
            .rev()
            .find_map(|l| key_on(l))
            .or_else(|| lines.iter().skip(at).find_map(|l| key_on(l)));
        found.map_or_else(KeyPath::root, |k| KeyPath::root().key(&k))
    }

    /// 1-based line of a byte offset.
    pub fn line_of(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        self.text.as_bytes()[..end]
            .iter()
            .filter(|b| **b == b'\n')
            .count()
            + 1
    }

    /// Line of the value at `key`, or of the deepest table on the way to it that exists (the
    /// place a missing key belongs).
    pub fn line_of_key(&self, key: &KeyPath) -> Option<usize> {
        let doc = DeTable::parse(&self.text).ok()?;
        let mut span = doc.span();
        let mut value: Option<&DeValue<'_>> = None;
        let mut table = Some(doc.get_ref());
        for seg in &key.0 {
            let next: Option<&Spanned<DeValue<'_>>> = match (seg, table, value) {
                (Seg::Key(k), Some(t), _) => t
                    .iter()
                    .find(|(name, _)| name.get_ref().as_ref() == k.as_str())
                    .map(|(name, v)| {
                        span = name.span();
                        v
                    }),
                (Seg::Index(i), _, Some(DeValue::Array(items))) => items.get(*i),
                _ => None,
            };
            let Some(next) = next else { break };
            if matches!(seg, Seg::Index(_)) {
                span = next.span();
            }
            value = Some(next.get_ref());
            table = next.get_ref().as_table();
        }
        Some(self.line_of(span.start))
    }

    /// An [`InputError`] at `key`, with the line looked up.
    pub fn error(&self, key: KeyPath, message: impl Into<String>) -> InputError {
        InputError {
            file: self.path.clone(),
            line: self.line_of_key(&key),
            key,
            message: message.into(),
        }
    }
}

/// The deepest key whose key or value span contains `span`. Table and array-of-tables spans
/// cover only their header, so every entry is searched, not just those inside a parent's span.
fn key_at(table: &DeTable<'_>, span: &Range<usize>, here: KeyPath) -> KeyPath {
    find_in_table(table, span, &here).unwrap_or(here)
}

fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    outer.start <= inner.start && inner.end <= outer.end.max(outer.start + 1)
}

fn find_in_table(table: &DeTable<'_>, span: &Range<usize>, here: &KeyPath) -> Option<KeyPath> {
    table.iter().find_map(|(name, value)| {
        let p = here.key(name.get_ref().as_ref());
        find_in_value(value, span, &p).or_else(|| {
            (contains(&value.span(), span) || contains(&name.span(), span)).then_some(p)
        })
    })
}

fn find_in_value(
    value: &Spanned<DeValue<'_>>,
    span: &Range<usize>,
    here: &KeyPath,
) -> Option<KeyPath> {
    match value.get_ref() {
        DeValue::Table(t) => find_in_table(t, span, here),
        DeValue::Array(items) => items.iter().enumerate().find_map(|(i, item)| {
            let p = here.index(i);
            find_in_value(item, span, &p).or_else(|| contains(&item.span(), span).then_some(p))
        }),
        _ => None,
    }
}
