//! The error of a robot description: where (source, line, joint, field) and what.

use std::fmt;

/// A number for a message, as Python's `{:g}` writes it: six significant digits, the
/// exponent form outside 1e-4..1e6 (`1e+300`, `0.0001`, `2.5e-07`, `50`).
pub fn num(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let e = x.abs().log10().floor() as i32;
    if (-4..6).contains(&e) {
        let s = format!("{:.*}", (5 - e).max(0) as usize, x);
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        return s;
    }
    let s = format!("{x:.5e}");
    let (m, ex) = s.split_once('e').expect("exponent form");
    let m = if m.contains('.') {
        m.trim_end_matches('0').trim_end_matches('.')
    } else {
        m
    };
    let ex: i32 = ex.parse().expect("an exponent");
    format!("{m}e{}{:02}", if ex < 0 { '-' } else { '+' }, ex.abs())
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_written_as_python_writes_them_with_g() {
        for (x, s) in [
            (1e300, "1e+300"),
            (1e-4, "0.0001"),
            (2.5e-7, "2.5e-07"),
            (50.0, "50"),
            (1e6, "1e+06"),
            (123456.7, "123457"),
            (-0.828427, "-0.828427"),
            (100.0, "100"),
            (0.0, "0"),
        ] {
            assert_eq!(num(x), s, "{x}");
        }
    }
}
