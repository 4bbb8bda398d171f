//! The error of a robot description: where (source, line, joint, field) and what.

use std::fmt;

/// A robot-description error: where (source, joint, field) and what.
///
/// Display and `Error` are written out rather than derived with `thiserror`: it would take the
/// field `source` (the file's name) for the error's cause.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    pub source: String,
    /// 1-based joint number, when the error belongs to one joint.
    pub joint: Option<usize>,
    /// Dotted field path, e.g. `link.inertia`.
    pub field: Option<String>,
    /// 1-based line in the source text, where it can be told.
    pub line: Option<usize>,
    pub message: String,
}

/// `source: line L: joint J: field `F`: message`, the parts that are known.
impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.source)?;
        if let Some(line) = self.line {
            write!(f, ": line {line}")?;
        }
        if let Some(j) = self.joint {
            write!(f, ": joint {j}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ": field `{field}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ModelError {}
