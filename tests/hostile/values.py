"""Hostile arguments for the public API, as JSON tokens (so that the tests draw them and the
worker builds them), and the calls they go into.

A call is ``{"call": name, "args": {slot: spec}}``; each slot not given takes its valid
default. A spec is ``{"tok": name}`` (the argument replaced by a hostile value),
``{"tok": name, "at": i}`` (element i of a vector replaced) or ``{"len": m}`` (a vector of the
wrong length). Every call is followed by what uses its result (a short closed-loop run for the
configuration objects), so that a bad value accepted at construction shows where it hurts.
"""

from __future__ import annotations

import math

TOKENS = (
    "nan", "inf", "-inf", "1e300", "-1e300", "1e-300", "-1", "0", "2**64", "-2**64", "2**63",
    "complex", "complex_real", "str_num", "str", "none", "true", "list", "selfref_dict",
    "selfref_list", "object", "bytes", "np_nan", "np_int64_max", "matrix",
)  # fmt: skip


def build(tok: str):
    import numpy as np

    if tok == "selfref_dict":
        d: dict = {"momentum": 1.0}
        d["self"] = d
        return d
    if tok == "selfref_list":
        a: list = [1.0]
        a.append(a)
        return a
    return {
        "nan": math.nan,
        "inf": math.inf,
        "-inf": -math.inf,
        "1e300": 1e300,
        "-1e300": -1e300,
        "1e-300": 1e-300,
        "-1": -1,
        "0": 0,
        "2**64": 2**64,
        "-2**64": -(2**64),
        "2**63": 2**63,
        "complex": 1.0 + 1.0j,
        "complex_real": complex(0.5, 0.0),
        "str_num": "1.0",
        "str": "abc",
        "none": None,
        "true": True,
        "list": [1.0, 2.0],
        "object": object(),
        "bytes": b"1",
        "np_nan": np.float64("nan"),
        "np_int64_max": np.int64(2**63 - 1),
        "matrix": np.ones((2, 2)),
    }[tok]


#: the calls and their slots: slot -> "scalar" or ("vector", length)
CALLS = {
    "Fault": {"kind": "scalar", "joint": "scalar", "onset": "scalar", "value": "scalar",
              "end": "scalar"},
    "Sensors.encoders": {"counts_per_rev": "scalar", "noise_counts": "scalar", "seed": "scalar"},
    "Sensors": {"resolution": ("vector", 5), "noise_std": ("vector", 5), "seed": "scalar"},
    "Residuals": {"nonlinear_observer": "scalar", "momentum_gain": "scalar",
                  "velocity_source": "scalar", "bank": ("vector", 3)},
    "Decision": {"thresholds": "scalar", "threshold": "scalar", "hold": "scalar",
                 "arm_time": "scalar", "isolation_window": "scalar", "persistence": "scalar",
                 "jump_ratio": "scalar"},
    "ClosedLoop": {"x0": ("vector", 10), "record_every": "scalar", "t_end": "scalar",
                   "stop_on": "scalar"},
    "design": {"q_e": ("vector", 5), "dt": "scalar", "controller_poles": ("vector", 10),
               "observer_poles": ("vector", 10)},
    "Robot.forward_dynamics": {"q": ("vector", 5), "qd": ("vector", 5), "v": ("vector", 5)},
    "inverse_kinematics": {"position": ("vector", 3), "pitch": "scalar", "yaw": "scalar"},
    "run_task": {"q0": ("vector", 5), "t_end": "scalar", "hold": "scalar",
                 "tolerance": "scalar", "check_interval": "scalar", "record_every": "scalar",
                 "motion_time": "scalar"},
}  # fmt: skip

#: slots whose hostile values may describe a long run (a huge horizon): a run stopped by
#: SIGINT after the timeout is then no failure
LONG_SLOTS = {("ClosedLoop", "t_end"), ("run_task", "t_end"), ("run_task", "hold"),
              ("Fault", "onset"), ("Fault", "end")}  # fmt: skip

_CACHE: dict = {}


def _ctx():
    if not _CACHE:
        import numpy as np

        import faultarm as fa
        from faultarm.design import design

        robot = fa.Robot.load("paper5")
        q_e = robot.configurations["operating_point"]
        _CACHE.update(
            robot=robot,
            q_e=q_e,
            design=design(robot, q_e),
            x0=np.concatenate([robot.configurations["home"], np.zeros(robot.n)]),
        )
    return _CACHE


def _arg(spec, default):
    """The argument of a slot: its default, or the default made hostile by ``spec``."""
    import numpy as np

    if spec is None:
        return default
    if "len" in spec:
        base = list(np.asarray(default, dtype=float).ravel())
        m = spec["len"]
        return np.asarray((base * (m // max(len(base), 1) + 1))[:m], dtype=float)
    v = build(spec["tok"])
    if "at" in spec:
        out = list(np.asarray(default).ravel())
        out[spec["at"]] = v
        return out
    return v


def call(name: str, specs: dict) -> dict:
    import numpy as np

    from faultarm.faults import Fault
    from faultarm.simulation import ClosedLoop, Decision, Residuals, Sensors

    if name == "design_of":  # a robot given by its description, designed at its operating point
        import faultarm as fa
        from faultarm.design import design

        robot = fa.Robot.from_dict(specs["robot"])
        design(robot, robot.configurations["operating_point"])
        return {"not_finite": []}
    c = _ctx()
    robot, d, x0, q_e = c["robot"], c["design"], c["x0"], c["q_e"]

    def a(slot, default):
        return _arg(specs.get(slot), default)

    def short_run(**kw):
        cl = ClosedLoop(robot, d, x0, **kw)
        res = cl.run(0.02)
        arrays = [res.q, res.qd, res.r_luenberger] + [
            r for r in (res.r_momentum, res.r_innovation, res.r_bank) if r is not None
        ]
        return {"not_finite": [] if all(np.all(np.isfinite(x)) for x in arrays) else ["state"]}

    if name == "Fault":
        f = Fault(
            a("kind", "sensor_offset"), a("joint", 2), a("onset", 0.01), a("value", 0.01),
            a("end", math.inf),
        )  # fmt: skip
        return short_run(faults=[f])
    if name == "Sensors.encoders":
        s = Sensors.encoders(robot, a("counts_per_rev", 4000), a("noise_counts", 0.5), a("seed", 0))
        return short_run(sensors=s)
    if name == "Sensors":
        base = Sensors.encoders(robot)
        s = Sensors(a("resolution", base.resolution), a("noise_std", base.noise_std), a("seed", 0))
        return short_run(sensors=s)
    if name == "Residuals":
        bank = a("bank", [200.0, 10.0, 5])
        r = Residuals(
            nonlinear_observer=a("nonlinear_observer", 1000.0),
            momentum_gain=a("momentum_gain", 50.0),
            velocity_source=a("velocity_source", "nonlinear_observer"),
            bank=tuple(bank) if isinstance(bank, (list, np.ndarray)) else bank,
        )
        return short_run(residuals=r)
    if name == "Decision":
        thr = a("thresholds", {"momentum": a("threshold", 1.5)})
        dec = Decision(
            thresholds=thr, hold=a("hold", 0.0), arm_time=a("arm_time", 0.0),
            isolation_window=a("isolation_window", 2e-3), persistence=a("persistence", 15e-3),
            jump_ratio=a("jump_ratio", 4.0),
        )  # fmt: skip
        return short_run(residuals=Residuals.fdi(), decision=dec)
    if name == "ClosedLoop":
        cl = ClosedLoop(robot, d, a("x0", x0), record_every=a("record_every", 1))
        res = cl.run(a("t_end", 0.02), stop_on=a("stop_on", None))
        ok = np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.qd))
        return {"not_finite": [] if ok else ["state"]}
    if name == "design":
        from faultarm.design import design

        kw = {}
        for slot, default in (
            ("dt", 1e-4),
            ("controller_poles", [-7.0 - k for k in range(10)]),
            ("observer_poles", [-35.0 - 5 * k for k in range(10)]),
        ):
            if slot in specs:
                kw[slot] = a(slot, default)
        dd = design(robot, a("q_e", q_e), **kw)
        ok = bool(np.all(np.isfinite(np.asarray(dd.K, dtype=float))))
        return {"not_finite": [] if ok else ["gains"]}
    if name == "Robot.forward_dynamics":
        qdd = robot.forward_dynamics(a("q", q_e), a("qd", np.zeros(5)), a("v", np.zeros(5)))
        return {"not_finite": [] if np.all(np.isfinite(qdd)) else ["qdd"]}
    if name == "inverse_kinematics":
        from faultarm.kinematics import inverse_kinematics

        sol = inverse_kinematics(
            robot, a("position", robot.position(q_e)), a("pitch", None), a("yaw", None)
        )
        return {"not_finite": [] if np.all(np.isfinite(sol.q)) else ["q"]}
    if name == "run_task":
        from faultarm import accommodation as acc

        opts = acc.SupervisorOptions(
            tolerance=a("tolerance", 1e-3), check_interval=a("check_interval", 0.05),
            record_every=a("record_every", 10), motion_time=a("motion_time", 0.5),
        )  # fmt: skip
        task = [acc.Goal.from_configuration(robot, q_e, hold=a("hold", 0.1))]
        out = acc.run_task(
            robot, task, q0=a("q0", robot.configurations["home"]), t_end=a("t_end", None),
            options=opts,
        )  # fmt: skip
        out.summary()
        return {"not_finite": []}
    raise ValueError(name)
