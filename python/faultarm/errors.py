"""Exceptions of faultarm. Each subclasses a built-in, so ``except ValueError`` catches bad input."""

from faultarm._core import RobotFileError, SimulationError


class IKError(ValueError):
    """An inverse-kinematics target cannot be reached; the message says why (joint, bound, distance)."""


class DesignError(ValueError):
    """A controller or observer design cannot be done (uncontrollable pair, bad poles, unstable step)."""


class ScenarioError(ValueError):
    """A scenario, fault specification or campaign file is invalid; the message names file and key."""


class FMECAError(ValueError):
    """An FMECA chart or a set of campaign records is invalid.

    The message names the file, the row (its index in ``rows`` and its component / failure mode,
    and the joint when a per-joint override is involved) and the field.
    """


__all__ = [
    "RobotFileError",
    "SimulationError",
    "IKError",
    "DesignError",
    "ScenarioError",
    "FMECAError",
]
