//! The robot as constants: modified Denavit-Hartenberg geometry (Khalil-Kleinfinger), link
//! inertias, DC-motor parameters, joint limits; parsing and validation of robot files.
//!
//! A robot file is TOML (or the same structure as JSON, which is how Python dicts arrive).
//! Every error names the source, the joint (1-based) and the field.

use crate::dynamics::KernelModel;
use crate::kinematics::sin_cos_deg;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Maximum number of joints of a serial chain handled by the core.
pub const MAX_JOINTS: usize = 7;

/// A robot-description error: where (source, joint, field) and what.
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

/// File-level description of a robot (what the TOML holds).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    pub name: String,
    /// Free text: where the numbers come from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Gravity vector in the base frame (m/s²).
    pub gravity: [f64; 3],
    pub joints: Vec<JointSpec>,
    /// Named configurations in degrees, e.g. `home_deg`, `operating_point_deg`.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub configurations_deg: std::collections::BTreeMap<String, Vec<f64>>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    pub alpha_deg: f64,
    pub d: f64,
    pub theta_deg: f64,
    pub r: f64,
    pub limits_deg: [f64; 2],
    pub link: LinkSpec,
    pub motor: MotorSpec,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: [[f64; 3]; 3],
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    pub rotor_inertia: f64,
    pub viscous_friction: f64,
    pub gear_ratio: f64,
    pub torque_constant: f64,
    pub amplifier_gain: f64,
    pub voltage_limit: f64,
}

/// One joint of the validated model, in SI units and radians.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub alpha: f64,
    pub sin_alpha: f64,
    pub cos_alpha: f64,
    pub d: f64,
    pub theta: f64,
    pub r: f64,
    pub limits: [f64; 2],
    pub mass: f64,
    /// Centre of mass in the joint's frame (m).
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass, in the joint's frame (kg m²).
    pub inertia: Matrix3<f64>,
    pub rotor_inertia: f64,
    pub viscous_friction: f64,
    pub gear_ratio: f64,
    pub torque_constant: f64,
    pub amplifier_gain: f64,
    pub voltage_limit: f64,
}

impl Joint {
    /// Reflected rotor inertia Ia N² (kg m², joint side).
    pub fn armature(&self) -> f64 {
        self.rotor_inertia * self.gear_ratio * self.gear_ratio
    }
    /// Reflected viscous friction Fv N² (N m s/rad, joint side).
    pub fn damping(&self) -> f64 {
        self.viscous_friction * self.gear_ratio * self.gear_ratio
    }
    /// Voltage-to-joint-torque gain N Kc K (N m/V).
    pub fn torque_per_volt(&self) -> f64 {
        self.gear_ratio * self.torque_constant * self.amplifier_gain
    }
}

/// The validated robot: constants only (the Model of a Model/Data split).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub spec: RobotSpec,
    pub gravity: Vector3<f64>,
    pub joints: Vec<Joint>,
    /// The constants the dynamics kernels read, derived from `joints` and `gravity`.
    kernel: KernelModel<f64>,
}

impl Model {
    pub fn n(&self) -> usize {
        self.joints.len()
    }

    pub fn kernel(&self) -> &KernelModel<f64> {
        &self.kernel
    }

    /// Parse and validate a TOML robot description. `source` names the file in errors.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self, ModelError> {
        let de = toml::Deserializer::parse(text).map_err(|e| ModelError {
            source: source.to_string(),
            joint: None,
            field: None,
            line: e.span().map(|s| text[..s.start].lines().count().max(1)),
            message: one_line(&e.to_string()),
        })?;
        let with_line = |mut e: ModelError| {
            if e.line.is_none() {
                e.line = find_line(text, e.joint, e.field.as_deref());
            }
            e
        };
        let spec: RobotSpec = serde_path_to_error::deserialize(de).map_err(|e| {
            with_line(path_error(
                source,
                e.path().to_string(),
                e.inner().to_string(),
            ))
        })?;
        Self::from_spec(spec, source).map_err(with_line)
    }

    /// Parse and validate the same structure given as JSON (how Python dicts arrive).
    pub fn from_json_str(text: &str, source: &str) -> Result<Self, ModelError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let spec: RobotSpec = serde_path_to_error::deserialize(&mut de)
            .map_err(|e| path_error(source, e.path().to_string(), e.inner().to_string()))?;
        Self::from_spec(spec, source)
    }

    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.spec).expect("a validated spec serializes")
    }

    pub fn to_json_string(&self) -> String {
        serde_json::to_string(&self.spec).expect("a validated spec serializes")
    }

    /// Validate a spec and convert it to SI/radians.
    pub fn from_spec(spec: RobotSpec, source: &str) -> Result<Self, ModelError> {
        let err = |joint: Option<usize>, field: &str, message: String| ModelError {
            source: source.to_string(),
            joint,
            field: Some(field.to_string()),
            line: None,
            message,
        };
        let n = spec.joints.len();
        if n == 0 || n > MAX_JOINTS {
            return Err(err(
                None,
                "joints",
                format!("a serial chain of 1 to {MAX_JOINTS} revolute joints is needed, got {n}"),
            ));
        }
        if spec.name.trim().is_empty() {
            return Err(err(None, "name", "must not be empty".into()));
        }
        for (k, g) in spec.gravity.iter().enumerate() {
            if !g.is_finite() {
                return Err(err(
                    None,
                    "gravity",
                    format!("component {k} is not finite ({g})"),
                ));
            }
        }
        let mut joints = Vec::with_capacity(n);
        for (i, js) in spec.joints.iter().enumerate() {
            let j = Some(i + 1);
            let finite = |field: &str, values: &[f64]| -> Result<(), ModelError> {
                match values.iter().find(|v| !v.is_finite()) {
                    Some(v) => Err(err(j, field, format!("must be finite, got {v}"))),
                    None => Ok(()),
                }
            };
            finite("alpha_deg", &[js.alpha_deg])?;
            finite("d", &[js.d])?;
            finite("theta_deg", &[js.theta_deg])?;
            finite("r", &[js.r])?;
            finite("limits_deg", &js.limits_deg)?;
            finite("link.mass", &[js.link.mass])?;
            finite("link.com", &js.link.com)?;
            finite("link.inertia", &js.link.inertia.concat())?;
            let m = &js.motor;
            for (field, v) in [
                ("motor.rotor_inertia", m.rotor_inertia),
                ("motor.viscous_friction", m.viscous_friction),
                ("motor.gear_ratio", m.gear_ratio),
                ("motor.torque_constant", m.torque_constant),
                ("motor.amplifier_gain", m.amplifier_gain),
                ("motor.voltage_limit", m.voltage_limit),
            ] {
                finite(field, &[v])?;
            }
            let [lo, hi] = js.limits_deg;
            if lo >= hi {
                return Err(err(
                    j,
                    "limits_deg",
                    format!("low ({lo}) must be below high ({hi})"),
                ));
            }
            if js.link.mass <= 0.0 {
                return Err(err(
                    j,
                    "link.mass",
                    format!("must be positive, got {}", js.link.mass),
                ));
            }
            let inertia = Matrix3::from_fn(|r, c| js.link.inertia[r][c]);
            check_inertia(&inertia).map_err(|msg| err(j, "link.inertia", msg))?;
            for (field, v) in [
                ("motor.rotor_inertia", m.rotor_inertia),
                ("motor.viscous_friction", m.viscous_friction),
            ] {
                if v < 0.0 {
                    return Err(err(j, field, format!("must be non-negative, got {v}")));
                }
            }
            for (field, v) in [
                ("motor.gear_ratio", m.gear_ratio),
                ("motor.torque_constant", m.torque_constant),
                ("motor.amplifier_gain", m.amplifier_gain),
                ("motor.voltage_limit", m.voltage_limit),
            ] {
                if v <= 0.0 {
                    return Err(err(j, field, format!("must be positive, got {v}")));
                }
            }
            let alpha = js.alpha_deg.to_radians();
            // exact at the multiples of 90° (the kernels then skip the products with 0 and 1)
            let (sin_alpha, cos_alpha) = sin_cos_deg(js.alpha_deg);
            let com = Vector3::from(js.link.com);
            joints.push(Joint {
                alpha,
                sin_alpha,
                cos_alpha,
                d: js.d,
                theta: js.theta_deg.to_radians(),
                r: js.r,
                limits: [lo.to_radians(), hi.to_radians()],
                mass: js.link.mass,
                com,
                inertia,
                rotor_inertia: m.rotor_inertia,
                viscous_friction: m.viscous_friction,
                gear_ratio: m.gear_ratio,
                torque_constant: m.torque_constant,
                amplifier_gain: m.amplifier_gain,
                voltage_limit: m.voltage_limit,
            });
        }
        for (name, values) in &spec.configurations_deg {
            let field = format!("configurations_deg.{name}");
            if values.len() != n {
                return Err(err(
                    None,
                    &field,
                    format!("needs {n} angles, got {}", values.len()),
                ));
            }
            if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                return Err(err(None, &field, format!("must be finite, got {v}")));
            }
        }
        let mut model = Model {
            gravity: Vector3::from(spec.gravity),
            joints,
            spec,
            kernel: KernelModel {
                joints: Vec::new(),
                gravity: Vector3::zeros(),
                customized: None,
            },
        };
        model.kernel = KernelModel::from_model(&model);
        Ok(model)
    }

    /// Joint limits (rad) as (low, high) vectors.
    pub fn limits(&self) -> (Vec<f64>, Vec<f64>) {
        (
            self.joints.iter().map(|j| j.limits[0]).collect(),
            self.joints.iter().map(|j| j.limits[1]).collect(),
        )
    }
}

/// A physically valid inertia about the centre of mass: symmetric, positive definite, and its
/// principal moments satisfy the triangle inequality (each at most the sum of the other two).
fn check_inertia(i: &Matrix3<f64>) -> Result<(), String> {
    let scale = i.abs().max().max(f64::MIN_POSITIVE);
    if (i - i.transpose()).abs().max() > 1e-12 * scale {
        return Err("must be symmetric".into());
    }
    let eig = i.symmetric_eigenvalues();
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    if a.min(b).min(c) <= 0.0 {
        return Err(format!(
            "must be positive definite, principal moments are ({a:.6e}, {b:.6e}, {c:.6e})"
        ));
    }
    let tol = 1e-9 * scale;
    if a > b + c + tol || b > a + c + tol || c > a + b + tol {
        return Err(format!(
            "principal moments ({a:.6e}, {b:.6e}, {c:.6e}) break the triangle inequality (each must be at most the sum of the other two)"
        ));
    }
    Ok(())
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Turn a serde path such as `joints[2].link.mass` into (joint 3, `link.mass`).
fn path_error(source: &str, path: String, message: String) -> ModelError {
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
fn find_line(text: &str, joint: Option<usize>, field: Option<&str>) -> Option<usize> {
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

/// The embedded reference robot `paper5` (TOML text).
pub const PAPER5_TOML: &str = include_str!("../python/faultarm/models/paper5.toml");

/// Names of the embedded robots and their TOML text.
pub fn embedded(name: &str) -> Option<&'static str> {
    match name {
        "paper5" => Some(PAPER5_TOML),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper5_loads() {
        let m = Model::from_toml_str(PAPER5_TOML, "paper5.toml").unwrap();
        assert_eq!(m.n(), 5);
        assert!((m.joints[0].r - 0.81).abs() < 1e-15);
        assert!((m.joints[1].alpha - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn errors_name_joint_and_field() {
        let bad = PAPER5_TOML.replacen("mass = 4.0", "mass = -4.0", 1);
        let e = Model::from_toml_str(&bad, "x.toml").unwrap_err();
        assert_eq!(e.joint, Some(2));
        assert_eq!(e.field.as_deref(), Some("link.mass"));
        let bad = PAPER5_TOML.replacen("gear_ratio = 100.0", "gear_ratio = 100.0\nfoo = 1", 1);
        let e = Model::from_toml_str(&bad, "x.toml").unwrap_err();
        assert_eq!(e.joint, Some(1));
        assert!(e.message.contains("unknown field"), "{e}");
    }

    #[test]
    fn triangle_inequality_is_checked() {
        let i = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 2.5));
        assert!(check_inertia(&i).unwrap_err().contains("triangle"));
        let i = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 2.0));
        assert!(check_inertia(&i).is_ok());
    }
}
