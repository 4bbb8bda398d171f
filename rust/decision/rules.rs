//! The isolation rules of the module doc of `decision`, each a function of what it reads, in
//! ratios r / threshold.

use super::FaultClass;
use nalgebra::DMatrix;

/// Persistence test (rule 3): a momentum residual whose mean over the last 0.25 ms before
/// t_d + `persistence` is at least this share of its window peak is a persisting torque (an
/// actuator fault); the response to a velocity step has decayed to about e^(−K_O · 13 ms)
/// ≈ 0.5 of it by then (K_O = 50/s).
pub const PERSISTENT_RATIO: f64 = 0.75;

/// Rule 1, the jump: the enabled innovation channel whose ratio went from below 1 (`previous`)
/// to above `jump_ratio` (`ratio`) in one step, the largest if several did; a measurement
/// jump, which no torque can cause. `None` when no channel jumped.
pub fn jump(ratio: &[f64], previous: &[f64], enabled: &[bool], jump_ratio: f64) -> Option<usize> {
    (0..enabled.len())
        .filter(|&c| enabled[c])
        .filter(|&c| ratio[c] > jump_ratio && previous[c] < 1.0)
        .max_by(|&a, &b| ratio[a].total_cmp(&ratio[b]))
}

/// Rule 2, the coupling: with momentum channel `j` the strongest (window peak ratio `pj`), a
/// sensor fault on j would give channel k the ratio E_k = P_j thr_j |M_kj| / M_jj / thr_k (the
/// motor mass matrix `mass` at the detection). If the largest E_k over the other enabled
/// channels is at least 1, the class is decided: sensor if that channel's peak since the
/// detection (`momentum_peaks[k]`) reached E_k / 2, actuator otherwise. `None` (a provisional
/// actuator fault, for the persistence test) when no channel could show the coupling, or
/// without a mass matrix.
pub fn coupling(
    j: usize,
    pj: f64,
    thresholds: &[f64],
    mass: Option<&DMatrix<f64>>,
    momentum_peaks: &[f64],
    enabled: &[bool],
) -> Option<FaultClass> {
    let n = enabled.len();
    let mut coupled: Option<(usize, f64)> = None;
    if let Some(m) = mass {
        for k in (0..n).filter(|&k| k != j && enabled[k]) {
            let e = pj * thresholds[j] * m[(k, j)].abs() / m[(j, j)] / thresholds[k];
            if coupled.is_none_or(|(_, best)| e > best) {
                coupled = Some((k, e));
            }
        }
    }
    match coupled {
        Some((k, e)) if e >= 1.0 => Some(if momentum_peaks[k] >= 0.5 * e {
            FaultClass::Sensor
        } else {
            FaultClass::Actuator
        }),
        _ => None,
    }
}

/// Rule 3, the persistence of a provisional actuator fault: the mean momentum ratio of the tail
/// (`tail_sum` over `tail_count` samples) against the window peak `window_peak`. A torque step
/// keeps the residual near its peak (at least `PERSISTENT_RATIO` of it) → actuator; a decaying
/// response with the joint's innovation above its threshold since the detection
/// (`innovation_peak` > 1: the measured motion stopped abruptly, a jam) → actuator; decaying
/// without → sensor (a drift stepped the velocity estimate).
pub fn persistence(
    tail_sum: f64,
    tail_count: usize,
    window_peak: f64,
    innovation_peak: f64,
) -> FaultClass {
    let pj = window_peak.max(f64::MIN_POSITIVE);
    let g = tail_sum / tail_count.max(1) as f64 / pj;
    if g >= PERSISTENT_RATIO || innovation_peak > 1.0 {
        FaultClass::Actuator
    } else {
        FaultClass::Sensor
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jump_fires_on_a_channel_that_crossed_from_below_one_to_the_jump_ratio() {
        let enabled = [true, true, true];
        // channel 1 jumps from 0.5 to 5 (> 4); channel 2 is high but was already above 1
        assert_eq!(
            jump(&[0.2, 5.0, 9.0], &[0.1, 0.5, 1.5], &enabled, 4.0),
            Some(1)
        );
        // two jumps: the larger
        assert_eq!(
            jump(&[6.0, 5.0, 0.0], &[0.1, 0.5, 0.0], &enabled, 4.0),
            Some(0)
        );
    }

    #[test]
    fn jump_does_not_fire_on_growth_below_the_ratio_or_on_a_disabled_channel() {
        // 3.9 is not above 4: a fast growth, not a jump
        assert_eq!(jump(&[3.9, 0.0], &[0.9, 0.0], &[true, true], 4.0), None);
        // a jump on a braked (disabled) joint is not seen
        assert_eq!(jump(&[0.0, 8.0], &[0.0, 0.2], &[true, false], 4.0), None);
    }

    /// A mass matrix with a strong coupling of joints 0 and 1 (M_10 / M_00 = 0.5) and none of
    /// joint 2.
    fn mass() -> DMatrix<f64> {
        DMatrix::from_row_slice(3, 3, &[2.0, 1.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 1.0])
    }

    #[test]
    fn coupling_names_a_sensor_fault_when_the_coupled_channel_follows() {
        let m = mass();
        // P_0 = 4: a sensor fault on 0 would give channel 1 the ratio 4 · 0.5 = 2 ≥ 1; channel 1
        // reached 1.2 ≥ 2 / 2 → sensor
        let class = coupling(0, 4.0, &[1.0; 3], Some(&m), &[4.0, 1.2, 0.0], &[true; 3]);
        assert_eq!(class, Some(FaultClass::Sensor));
    }

    #[test]
    fn coupling_names_an_actuator_fault_when_the_coupled_channel_stays_quiet() {
        let m = mass();
        // the same E_1 = 2, but channel 1 stayed at 0.3 < 1 → actuator on 0 alone
        let class = coupling(0, 4.0, &[1.0; 3], Some(&m), &[4.0, 0.3, 0.0], &[true; 3]);
        assert_eq!(class, Some(FaultClass::Actuator));
    }

    #[test]
    fn coupling_stays_provisional_without_a_channel_that_could_show_it() {
        let m = mass();
        // P_0 = 1.5: E_1 = 0.75 < 1, no channel could tell
        assert_eq!(
            coupling(0, 1.5, &[1.0; 3], Some(&m), &[1.5, 0.7, 0.0], &[true; 3]),
            None
        );
        // joint 2 is coupled to nothing
        assert_eq!(
            coupling(2, 9.0, &[1.0; 3], Some(&m), &[0.0, 0.0, 9.0], &[true; 3]),
            None
        );
        // the coupled channel disabled, or no mass matrix
        assert_eq!(
            coupling(
                0,
                4.0,
                &[1.0; 3],
                Some(&m),
                &[4.0, 1.2, 0.0],
                &[true, false, true]
            ),
            None
        );
        assert_eq!(
            coupling(0, 4.0, &[1.0; 3], None, &[4.0, 1.2, 0.0], &[true; 3]),
            None
        );
    }

    #[test]
    fn persistence_tells_a_held_torque_from_a_decaying_response() {
        // the tail at 0.8 of the peak: a persisting torque
        assert_eq!(persistence(8.0, 10, 1.0, 0.0), FaultClass::Actuator);
        // decayed to 0.5 of the peak, innovation quiet: a sensor fault
        assert_eq!(persistence(5.0, 10, 1.0, 0.2), FaultClass::Sensor);
        // decayed, but the innovation fired: a jam
        assert_eq!(persistence(5.0, 10, 1.0, 1.5), FaultClass::Actuator);
        // the boundary is inclusive
        assert_eq!(
            persistence(PERSISTENT_RATIO * 4.0, 4, 1.0, 0.0),
            FaultClass::Actuator
        );
    }
}
