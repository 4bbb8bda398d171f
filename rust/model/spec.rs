//! What a robot file holds (TOML, or the same structure as JSON): the serde structures, in the
//! file's units (degrees, SI otherwise).

use serde::{Deserialize, Deserializer, Serialize};

/// A list of exactly `N` numbers (a fixed-size array read as a list, its length checked: a
/// TOML array longer than `N` is an error, not cut to its first `N`).
fn exact<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    let len = v.len();
    v.try_into()
        .map_err(|_| serde::de::Error::custom(format!("expected a list of {N} numbers, got {len}")))
}

/// A 3 x 3 matrix as a list of three rows of three numbers, each length checked.
fn exact3x3<'de, D: Deserializer<'de>>(d: D) -> Result<[[f64; 3]; 3], D::Error> {
    let rows = Vec::<Vec<f64>>::deserialize(d)?;
    let n = rows.len();
    let err = |what: String| serde::de::Error::custom(what);
    if n != 3 {
        return Err(err(format!("expected 3 rows of 3 numbers, got {n} rows")));
    }
    let mut m = [[0.0; 3]; 3];
    for (r, row) in rows.into_iter().enumerate() {
        let len = row.len();
        m[r] = row.try_into().map_err(|_| {
            err(format!(
                "expected 3 rows of 3 numbers, row {} has {len}",
                r + 1
            ))
        })?;
    }
    Ok(m)
}

/// File-level description of a robot (what the TOML holds).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    pub name: String,
    /// Free text: where the numbers come from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Gravity vector in the base frame (m/s²).
    #[serde(deserialize_with = "exact")]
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
    #[serde(deserialize_with = "exact")]
    pub limits_deg: [f64; 2],
    pub link: LinkSpec,
    pub motor: MotorSpec,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    pub mass: f64,
    #[serde(deserialize_with = "exact")]
    pub com: [f64; 3],
    #[serde(deserialize_with = "exact3x3")]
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
