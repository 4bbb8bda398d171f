"""Fault detection and isolation on all joints: set-up, thresholds, isolation, signatures.

Residual families (computed per step in the Rust core, see ``rust/decision/``):

* ``momentum`` (N m): generalized-momentum residual, ṙ = K_O (τ_f − r) for a joint torque
  fault τ_f; one decoupled channel per joint. Its velocity comes from the nonlinear observer.
* ``innovation`` (rad): output error y − q̂ of the nonlinear observer (1000 rad/s); a sensor
  jump shows on its own channel at the very sample it happens.
* ``observer_bank`` (rad): observer j of the bank corrects joint j slowly (10 rad/s) and the
  others fast (200 rad/s); its output error on joint j shows slow sensor faults of joint j.
* ``luenberger`` (rad): the paper's residual y − ŷ of the linear observer, kept for comparison;
  it takes no part in the decision here (it raises false alarms during the motion).

Modules: :mod:`~faultarm.fdi.setup` (:class:`FDISetup`), :mod:`~faultarm.fdi.thresholds` (the
one threshold rule and its calibration; the adaptive envelope's and the CUSUM's calibration,
``docs/decisions.md``), :mod:`~faultarm.fdi.isolation` (the core's isolation
read back and scored), :mod:`~faultarm.fdi.signatures` (the signature table). What the
isolation achieves on paper5, pair by pair, is in ``docs/fdi.md``.

Joints are 1-based in every public function, as in the paper.
"""

from faultarm.faults import FAULT_MODELS, expected_isolation, fault_class
from faultarm.fdi.isolation import isolation_table, summary_events
from faultarm.fdi.setup import FDISetup, OnsetState, nominal_fault, onset_state, perturbed_robot
from faultarm.fdi.signatures import (
    ISOLABILITY_WINDOW,
    SignatureTable,
    detectable_modes,
    failure_mode,
    isolable_modes,
    predicted_signatures,
    simulated_signatures,
    structural_signatures,
)
from faultarm.fdi.thresholds import (
    DETECTION_FAMILIES,
    PAPER5_THRESHOLDS,
    THRESHOLD_FLOORS,
    THRESHOLD_MARGIN,
    AdaptiveThresholds,
    CusumCalibration,
    Thresholds,
    apply_threshold_rule,
    calibrate_adaptive,
    calibrate_cusum,
    calibrate_thresholds,
    calibration_seeds,
    default_decision,
    is_reference_robot,
    result_peaks,
    thresholds_from_peaks,
)

#: Nominal magnitude of each fault model (SI), from the registry.
NOMINAL_MAGNITUDES: dict[str, float] = {k: m.nominal for k, m in FAULT_MODELS.items()}
#: Faults that leave no trace on a joint at rest, from the registry.
MOTION_FAULTS: tuple[str, ...] = tuple(k for k, m in FAULT_MODELS.items() if m.needs_motion)

__all__ = [
    "DETECTION_FAMILIES",
    "NOMINAL_MAGNITUDES",
    "MOTION_FAULTS",
    "THRESHOLD_MARGIN",
    "THRESHOLD_FLOORS",
    "FDISetup",
    "Thresholds",
    "apply_threshold_rule",
    "calibrate_thresholds",
    "calibrate_adaptive",
    "calibrate_cusum",
    "AdaptiveThresholds",
    "CusumCalibration",
    "calibration_seeds",
    "default_decision",
    "is_reference_robot",
    "result_peaks",
    "PAPER5_THRESHOLDS",
    "fault_class",
    "expected_isolation",
    "SignatureTable",
    "structural_signatures",
    "simulated_signatures",
    "predicted_signatures",
    "detectable_modes",
    "isolable_modes",
    "failure_mode",
    "ISOLABILITY_WINDOW",
    "onset_state",
    "isolation_table",
    "summary_events",
    "nominal_fault",
    "perturbed_robot",
    "thresholds_from_peaks",
    "OnsetState",
]
