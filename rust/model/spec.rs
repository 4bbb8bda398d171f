//! What a robot file holds (TOML, or the same structure as JSON): the serde structures, in the
//! file's units (degrees, SI otherwise).

use serde::{Deserialize, Serialize};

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
