//! Where in a robot file's text an error is: serde's paths turned into (joint, field), and the
//! line of a field found by a scan of the TOML text.

use super::error::ModelError;

pub(super) fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Turn a serde path such as `joints[2].link.mass` into (joint 3, `link.mass`).
pub(super) fn path_error(source: &str, path: String, message: String) -> ModelError {
    let message = one_line(&message);
    // a missing key is reported at its parent table: name the key itself
    let missing = message
        .find("missing field `")
        .map(|k| &message[k + "missing field `".len()..]);
    let path = match missing.and_then(|m| m.split('`').next()) {
        Some(key) if path == "." || path.is_empty() => key.to_string(),
        Some(key) => format!("{path}.{key}"),
        None => path,
    };
    if let Some(rest) = path.strip_prefix("joints[") {
        if let Some(close) = rest.find(']') {
            if let Ok(idx) = rest[..close].parse::<usize>() {
                let field = rest[close + 1..].trim_start_matches('.').to_string();
                return ModelError {
                    source: source.to_string(),
                    joint: Some(idx + 1),
                    field: if field.is_empty() { None } else { Some(field) },
                    line: None,
                    message,
                };
            }
        }
    }
    ModelError {
        source: source.to_string(),
        joint: None,
        field: if path == "." || path.is_empty() {
            None
        } else {
            Some(path)
        },
        line: None,
        message,
    }
}

/// The 1-based line of `field` (dotted, e.g. `link.mass`) of `joint` (1-based) in a robot
/// TOML text, or of the joint's table when the key is absent. A plain scan of table headers
/// and keys, enough for the robot-file layout.
pub(super) fn find_line(text: &str, joint: Option<usize>, field: Option<&str>) -> Option<usize> {
    let field = field?;
    let (table, key) = match field.rsplit_once('.') {
        Some((t, k)) => (t, k),
        None => ("", field),
    };
    let key = key.split('[').next().unwrap_or(key);
    let mut current_joint = 0usize;
    let mut top_level = true;
    let mut current_table = String::new();
    let mut table_line = None;
    for (idx, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            let name = line.trim_matches(|c| c == '[' || c == ']').trim();
            if name == "joints" && line.starts_with("[[") {
                top_level = false;
                current_joint += 1;
                current_table = String::new();
            } else if let Some(sub) = name.strip_prefix("joints.") {
                current_table = sub.to_string();
            } else {
                top_level = true;
                current_table = name.to_string();
            }
            let here = match joint {
                Some(j) => !top_level && current_joint == j && current_table == table,
                None => top_level && current_table == table,
            };
            if here && table_line.is_none() {
                table_line = Some(idx + 1);
            }
            continue;
        }
        let in_place = match joint {
            Some(j) => !top_level && current_joint == j && current_table == table,
            None => top_level && current_table == table,
        };
        if in_place {
            if let Some(rest) = line.strip_prefix(key) {
                if rest.trim_start().starts_with('=') {
                    return Some(idx + 1);
                }
            }
        }
    }
    table_line
}
