//! Fault specifications and how each one alters the plant input, the plant or the measurement.
//!
//! Joints are indexed from 0 here; the Python layer speaks 1-based joint numbers.

/// What goes wrong.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// Measurement offset δ (rad): y = q + δ (the paper's Km fm).
    SensorOffset(f64),
    /// Measurement drift ρ (rad/s): y = q + ρ (t − onset).
    SensorDrift(f64),
    /// The measurement freezes at its value at the onset.
    SensorStuck,
    /// Additive joint torque (N m) (the paper's Kd fd).
    ActuatorTorque(f64),
    /// The amplifier delivers this voltage (V) whatever it is asked
    /// (the paper's fd = B(q)(v_sat − v)).
    AmplifierSaturation(f64),
    /// Loss of effectiveness: the applied voltage is this factor (0..1) times the commanded one.
    ActuatorEffectiveness(f64),
    /// The joint jams: its velocity is held at zero and its reaction absorbed.
    JointLocked,
}

/// One fault model as the core knows it: its name, the class of component it hits, and the
/// name and SI unit of its one parameter (`None`: the model has no parameter).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FaultModelInfo {
    pub name: &'static str,
    pub class: &'static str,
    pub parameter: Option<&'static str>,
    pub unit: Option<&'static str>,
}

/// The fault models of the core, in a fixed order: the one list every other layer reads
/// (the Python registry `faultarm.faults` is checked against it).
pub const FAULT_MODELS: [FaultModelInfo; 7] = [
    FaultModelInfo {
        name: "sensor_offset",
        class: "sensor",
        parameter: Some("offset"),
        unit: Some("rad"),
    },
    FaultModelInfo {
        name: "sensor_drift",
        class: "sensor",
        parameter: Some("rate"),
        unit: Some("rad/s"),
    },
    FaultModelInfo {
        name: "sensor_stuck",
        class: "sensor",
        parameter: None,
        unit: None,
    },
    FaultModelInfo {
        name: "actuator_torque",
        class: "actuator",
        parameter: Some("torque"),
        unit: Some("N m"),
    },
    FaultModelInfo {
        name: "amplifier_saturation",
        class: "actuator",
        parameter: Some("voltage"),
        unit: Some("V"),
    },
    FaultModelInfo {
        name: "actuator_effectiveness",
        class: "actuator",
        parameter: Some("factor"),
        unit: Some("1"),
    },
    FaultModelInfo {
        name: "joint_locked",
        class: "actuator",
        parameter: None,
        unit: None,
    },
];

impl FaultKind {
    /// The fault model `name` with parameter `value` (ignored by the models without one).
    pub fn from_name(name: &str, value: f64) -> Option<FaultKind> {
        Some(match name {
            "sensor_offset" => FaultKind::SensorOffset(value),
            "sensor_drift" => FaultKind::SensorDrift(value),
            "sensor_stuck" => FaultKind::SensorStuck,
            "actuator_torque" => FaultKind::ActuatorTorque(value),
            "amplifier_saturation" => FaultKind::AmplifierSaturation(value),
            "actuator_effectiveness" => FaultKind::ActuatorEffectiveness(value),
            "joint_locked" => FaultKind::JointLocked,
            _ => return None,
        })
    }

    /// The name of this fault model in [`FAULT_MODELS`].
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::SensorOffset(_) => "sensor_offset",
            FaultKind::SensorDrift(_) => "sensor_drift",
            FaultKind::SensorStuck => "sensor_stuck",
            FaultKind::ActuatorTorque(_) => "actuator_torque",
            FaultKind::AmplifierSaturation(_) => "amplifier_saturation",
            FaultKind::ActuatorEffectiveness(_) => "actuator_effectiveness",
            FaultKind::JointLocked => "joint_locked",
        }
    }

    /// The model's parameter, `None` for the models without one.
    pub fn value(&self) -> Option<f64> {
        match *self {
            FaultKind::SensorOffset(x)
            | FaultKind::SensorDrift(x)
            | FaultKind::ActuatorTorque(x)
            | FaultKind::AmplifierSaturation(x)
            | FaultKind::ActuatorEffectiveness(x) => Some(x),
            FaultKind::SensorStuck | FaultKind::JointLocked => None,
        }
    }

    /// Its entry in [`FAULT_MODELS`].
    pub fn info(&self) -> &'static FaultModelInfo {
        let name = self.name();
        FAULT_MODELS
            .iter()
            .find(|m| m.name == name)
            .expect("every kind is listed")
    }

    pub fn is_sensor(&self) -> bool {
        matches!(
            self,
            FaultKind::SensorOffset(_) | FaultKind::SensorDrift(_) | FaultKind::SensorStuck
        )
    }
}

/// A fault on one joint over [onset, end).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    pub kind: FaultKind,
    pub joint: usize,
    pub onset: f64,
    pub end: f64,
}

impl Fault {
    #[inline]
    pub fn active(&self, t: f64) -> bool {
        t >= self.onset && t < self.end
    }
}

/// Apply the amplifier faults active at `t` to the voltages `v` (clipped commands), in place.
pub fn apply_to_voltage(faults: &[Fault], t: f64, v: &mut [f64]) {
    for f in faults.iter().filter(|f| f.active(t)) {
        match f.kind {
            FaultKind::AmplifierSaturation(vs) => v[f.joint] = vs,
            FaultKind::ActuatorEffectiveness(k) => v[f.joint] *= k,
            _ => {}
        }
    }
}

/// Add the active additive torque faults to the joint torques.
pub fn apply_to_torque(faults: &[Fault], t: f64, tau: &mut [f64]) {
    for f in faults.iter().filter(|f| f.active(t)) {
        if let FaultKind::ActuatorTorque(x) = f.kind {
            tau[f.joint] += x;
        }
    }
}

/// Apply the sensor faults active at `t` to the measurement `y` in place. `stuck` keeps the
/// frozen values: a stuck sensor holds the value it had at its first faulty sample.
pub fn apply_to_measurement(faults: &[Fault], t: f64, y: &mut [f64], stuck: &mut [Option<f64>]) {
    for (k, f) in faults.iter().enumerate() {
        if !f.active(t) {
            if matches!(f.kind, FaultKind::SensorStuck) {
                stuck[k] = None;
            }
            continue;
        }
        match f.kind {
            FaultKind::SensorOffset(d) => y[f.joint] += d,
            FaultKind::SensorDrift(rate) => y[f.joint] += rate * (t - f.onset),
            FaultKind::SensorStuck => {
                let held = *stuck[k].get_or_insert(y[f.joint]);
                y[f.joint] = held;
            }
            _ => {}
        }
    }
}

/// Joints jammed by an active `JointLocked` fault, written into `locked` (or-ed).
pub fn jammed(faults: &[Fault], t: f64, locked: &mut [bool]) {
    for f in faults.iter().filter(|f| f.active(t)) {
        if matches!(f.kind, FaultKind::JointLocked) {
            locked[f.joint] = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_model_round_trips_through_its_name() {
        for info in FAULT_MODELS {
            let k = FaultKind::from_name(info.name, 0.25).expect(info.name);
            assert_eq!(k.name(), info.name);
            assert_eq!(k.is_sensor(), info.class == "sensor", "{}", info.name);
            assert_eq!(
                info.parameter.is_some(),
                info.unit.is_some(),
                "{}",
                info.name
            );
        }
        assert!(FaultKind::from_name("sensor_offst", 0.0).is_none());
    }

    fn on(kind: FaultKind, joint: usize) -> Fault {
        Fault {
            kind,
            joint,
            onset: 1.0,
            end: 2.0,
        }
    }

    #[test]
    fn a_fault_is_active_on_its_half_open_interval() {
        let f = on(FaultKind::SensorOffset(0.1), 0);
        assert!(!f.active(0.999_999));
        assert!(f.active(1.0), "onset included");
        assert!(f.active(1.999_999));
        assert!(!f.active(2.0), "end excluded");
    }

    #[test]
    fn amplifier_faults_replace_or_scale_the_voltage_of_their_joint_only() {
        let faults = [
            on(FaultKind::AmplifierSaturation(24.0), 0),
            on(FaultKind::ActuatorEffectiveness(0.25), 1),
            on(FaultKind::ActuatorTorque(5.0), 2),
        ];
        let mut v = [3.0, 4.0, 5.0];
        apply_to_voltage(&faults, 0.5, &mut v);
        assert_eq!(v, [3.0, 4.0, 5.0], "before the onset");
        apply_to_voltage(&faults, 1.5, &mut v);
        assert_eq!(
            v,
            [24.0, 1.0, 5.0],
            "a torque fault leaves the voltage alone"
        );
        let mut v = [3.0, 4.0, 5.0];
        apply_to_voltage(&faults, 2.0, &mut v);
        assert_eq!(v, [3.0, 4.0, 5.0], "after the end");
    }

    #[test]
    fn torque_faults_add_to_their_joint_while_active() {
        let faults = [
            on(FaultKind::ActuatorTorque(5.0), 1),
            on(FaultKind::ActuatorTorque(-1.0), 1),
            on(FaultKind::AmplifierSaturation(24.0), 0),
        ];
        let mut tau = [1.0, 2.0];
        apply_to_torque(&faults, 1.5, &mut tau);
        assert_eq!(
            tau,
            [1.0, 6.0],
            "two faults on one joint add up; no voltage fault here"
        );
        let mut tau = [1.0, 2.0];
        apply_to_torque(&faults, 0.0, &mut tau);
        assert_eq!(tau, [1.0, 2.0]);
    }

    #[test]
    fn offset_and_drift_shift_the_measurement() {
        let faults = [
            on(FaultKind::SensorOffset(0.1), 0),
            on(FaultKind::SensorDrift(0.5), 1),
        ];
        let mut stuck = [None, None];
        let mut y = [1.0, 1.0];
        apply_to_measurement(&faults, 1.5, &mut y, &mut stuck);
        assert_eq!(y, [1.1, 1.25], "drift ρ (t − onset)");
        let mut y = [1.0, 1.0];
        apply_to_measurement(&faults, 2.5, &mut y, &mut stuck);
        assert_eq!(y, [1.0, 1.0], "after the end");
    }

    #[test]
    fn a_stuck_sensor_holds_its_first_faulty_sample_and_releases_after_the_end() {
        let faults = [on(FaultKind::SensorStuck, 1)];
        let mut stuck = [None];
        let mut read = |t: f64, q: f64| {
            let mut y = [q, q];
            apply_to_measurement(&faults, t, &mut y, &mut stuck);
            y
        };
        assert_eq!(
            read(0.9, 0.3),
            [0.3, 0.3],
            "before the onset the sensor follows"
        );
        assert_eq!(read(1.0, 0.4), [0.4, 0.4], "the first faulty sample");
        assert_eq!(read(1.5, 0.7), [0.7, 0.4], "held, joint 0 unaffected");
        assert_eq!(read(1.9, -2.0), [-2.0, 0.4]);
        assert_eq!(read(2.0, 0.8), [0.8, 0.8], "released at the end");
        // a second fault interval holds its own first sample, not the old one
        let faults = [Fault {
            onset: 2.5,
            end: 3.0,
            ..faults[0]
        }];
        let mut y = [0.0, 0.9];
        apply_to_measurement(&faults, 2.5, &mut y, &mut stuck);
        assert_eq!(y, [0.0, 0.9]);
    }

    #[test]
    fn a_jam_locks_its_joint_while_active_and_keeps_other_locks() {
        let faults = [
            on(FaultKind::JointLocked, 2),
            on(FaultKind::ActuatorTorque(1.0), 0),
        ];
        let mut locked = [false, true, false];
        jammed(&faults, 0.5, &mut locked);
        assert_eq!(locked, [false, true, false]);
        jammed(&faults, 1.0, &mut locked);
        assert_eq!(
            locked,
            [false, true, true],
            "or-ed with the brake on joint 1"
        );
        let mut locked = [false; 3];
        jammed(&faults, 2.0, &mut locked);
        assert_eq!(locked, [false; 3]);
    }
}
