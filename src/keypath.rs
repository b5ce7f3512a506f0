//! Paths to a value in a structured input, such as `axle[1].mass` or `suspension[0].damping`.
//!
//! Validation anywhere in the engine reports *which* value is wrong as a [`KeyPath`]; the study
//! layer turns the path into a file line. The path knows nothing of files itself.

use std::fmt;

/// One step of a [`KeyPath`].
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// A 0-based index into an array (of tables).
    Index(usize),
}

/// Where a value sits, from the document root.
///
/// ```
/// use speedbump::keypath::KeyPath;
/// let p = KeyPath::root().key("axle").index(1).key("mass");
/// assert_eq!(p.to_string(), "axle[1].mass");
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct KeyPath(pub Vec<Seg>);

impl KeyPath {
    /// The document root (an empty path).
    pub fn root() -> Self {
        Self(Vec::new())
    }

    /// This path followed by a table key.
    pub fn key(&self, key: &str) -> Self {
        let mut segs = self.0.clone();
        segs.push(Seg::Key(key.to_owned()));
        Self(segs)
    }

    /// This path followed by an array index.
    pub fn index(&self, i: usize) -> Self {
        let mut segs = self.0.clone();
        segs.push(Seg::Index(i));
        Self(segs)
    }

    /// `other` appended to this path.
    pub fn join(&self, other: &KeyPath) -> Self {
        let mut segs = self.0.clone();
        segs.extend(other.0.iter().cloned());
        Self(segs)
    }

    /// The last table key of the path, if any.
    pub fn last_key(&self) -> Option<&str> {
        self.0.iter().rev().find_map(|s| match s {
            Seg::Key(k) => Some(k.as_str()),
            Seg::Index(_) => None,
        })
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("(document)");
        }
        for (i, seg) in self.0.iter().enumerate() {
            match seg {
                Seg::Key(k) if i == 0 => write!(f, "{k}")?,
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}
