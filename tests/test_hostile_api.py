"""Hostile arguments to the public API (issue 17): NaN and inf, huge, negative, wrong length,
complex, strings, self-referencing containers, 2**64 into Fault, Sensors, Residuals, Decision,
ClosedLoop, design, Robot.forward_dynamics, inverse_kinematics and run_task. Each call gives a
valid, finite result or one of the library's errors (``faultarm.errors``) in one line naming the
argument; never an OverflowError or TypeError from deep inside, a RecursionError, a crash or a
hang. Then the long runs: a run beyond memory ends with the library's memory error under an
address-space cap (not an abort), SIGINT stops a run within a second, the errors pickle, one
ClosedLoop run from two threads is refused clearly, and stiff or badly scaled arms are
controllable.
"""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from hostile import check, examples, pool
from hostile.values import CALLS, LONG_SLOTS, TOKENS
from hypothesis import given, settings
from hypothesis import strategies as st

import faultarm
from faultarm import errors

TIMEOUT_S = 20.0

#: hostile values that are never a valid argument of the numeric slots: each must be refused
REFUSED = {"nan", "np_nan", "str", "str_num", "none", "selfref_dict", "selfref_list", "object",
           "bytes", "matrix", "list", "complex", "inf", "-inf"}  # fmt: skip
#: (call, slot) -> hostile values that mean something there (None: the default or "off";
#: inf: no end, never detect; complex: poles)
ALLOWED = {
    ("Fault", "end"): {"inf"},
    ("inverse_kinematics", "pitch"): {"none"},
    ("inverse_kinematics", "yaw"): {"none"},
    ("run_task", "t_end"): {"none"},
    ("ClosedLoop", "stop_on"): {"none"},
    ("design", "controller_poles"): {"complex"},
    ("design", "observer_poles"): {"complex"},
    ("Decision", "threshold"): {"inf"},
    ("Decision", "arm_time"): {"inf"},  # never armed (the supervisor disarms so while it replans)
    ("Residuals", "nonlinear_observer"): {"none"},
    ("Residuals", "momentum_gain"): {"none"},
    ("Residuals", "bank"): {"none"},
}
#: names a message may use for an argument, beyond the slot's own name
ALIASES = {
    "threshold": {"thresholds", "momentum"},
    "controller_poles": {"poles", "controller"},
    "observer_poles": {"poles", "observer"},
    "q_e": {"q_e", "operating point"},
    "x0": {"x0", "initial state"},
    "t_end": {"t_end", "t_end_s", "horizon"},
    "counts_per_rev": {"counts_per_rev", "counts"},
    "noise_counts": {"noise_counts", "noise"},
}


def api_expectation(name: str, slot: str, spec: dict) -> str | None:
    if "len" in spec:
        return f"a vector of length {spec['len']}"
    tok = spec["tok"]
    if tok in ALLOWED.get((name, slot), ()):
        return None
    if tok in REFUSED:
        return f"{tok} as {slot}"
    return None


def arg_names(slot: str) -> set[str]:
    return {slot, slot.replace("_", " "), slot.split("_")[-1]} | ALIASES.get(slot, set())


@st.composite
def api_cases(draw):
    name = draw(st.sampled_from(sorted(CALLS)))
    slot = draw(st.sampled_from(sorted(CALLS[name])))
    kind = CALLS[name][slot]
    tok = st.sampled_from(TOKENS)
    if kind == "scalar":
        spec = {"tok": draw(tok)}
    else:
        n = kind[1]
        spec = draw(
            st.one_of(
                st.builds(lambda t, i: {"tok": t, "at": i}, tok, st.integers(0, n - 1)),
                st.sampled_from([{"len": 0}, {"len": n - 1}, {"len": n + 1}, {"len": 2 * n}]),
                tok.map(lambda t: {"tok": t}),
            )
        )
    return name, slot, spec


def describe(name: str, slot: str, spec: dict) -> str:
    if "len" in spec:
        return f"{name}({slot}=<{spec['len']} elements>)"
    if "at" in spec:
        return f"{name}({slot}[{spec['at']}]={spec['tok']})"
    return f"{name}({slot}={spec['tok']})"


@settings(max_examples=examples("api"))
@given(case=api_cases())
def test_hostile_argument(case):
    name, slot, spec = case
    ans = pool().run({"op": "api", "call": name, "args": {slot: spec}}, TIMEOUT_S)
    v = check.library_violations(
        ans, file=None, names=arg_names(slot), must_refuse=api_expectation(name, slot, spec),
        long_ok=(name, slot) in LONG_SLOTS,
    )  # fmt: skip
    v = [("message misses the argument", d) if c == "message misses the key" else (c, d)
         for c, d in v]  # fmt: skip
    if ans.get("status") == "ok" and ans.get("not_finite"):
        v = [x for x in v if x[0] != "silent divergence"]
        v.append(("non-finite result", f"{ans['not_finite']} not finite, no error"))
    check.record("test_hostile_argument", describe(name, slot, spec), v)


@pytest.mark.parametrize(
    "call, slot, spec",
    [
        ("ClosedLoop", "record_every", {"tok": "-1"}),
        ("Sensors.encoders", "seed", {"tok": "2**64"}),
        ("Fault", "onset", {"tok": "str_num"}),
        ("Decision", "thresholds", {"tok": "selfref_dict"}),
        ("Robot.forward_dynamics", "qd", {"tok": "1e300", "at": 1}),
        ("Robot.forward_dynamics", "q", {"tok": "complex", "at": 0}),
    ],
)
def test_the_issues_api_examples(call, slot, spec):
    """The examples of issue 17, class 12, one by one (the property above draws them too)."""
    ans = pool().run({"op": "api", "call": call, "args": {slot: spec}}, TIMEOUT_S)
    v = check.library_violations(
        ans, file=None, names=arg_names(slot), must_refuse=api_expectation(call, slot, spec),
        long_ok=False,
    )  # fmt: skip
    if ans.get("status") == "ok" and ans.get("not_finite"):
        v = [x for x in v if x[0] != "silent divergence"]
        v.append(("non-finite result", f"{ans['not_finite']} not finite, no error"))
    check.record("test_the_issues_api_examples", describe(call, slot, spec), v)


# --------------------------------------------------------------------------- long runs
SCRIPT = textwrap.dedent(
    """
    import resource, sys, time
    cap = int(sys.argv[3])
    if cap:
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    import numpy as np
    import faultarm as fa
    from faultarm.design import design
    from faultarm.errors import SimulationError
    from faultarm.simulate import ClosedLoop, Decision, Residuals
    robot = fa.Robot.load("paper5")
    d = design(robot, robot.configurations["operating_point"])
    x0 = np.concatenate([robot.configurations["home"], np.zeros(robot.n)])
    cl = ClosedLoop(robot, d, x0, residuals=Residuals.fdi(),
                    decision=Decision(thresholds={"momentum": 1.5}), record_every=int(sys.argv[2]))
    print("running", flush=True)
    t0 = time.monotonic()
    try:
        res = cl.run(float(sys.argv[1]))
    except SimulationError as e:
        print(f"SimulationError after {time.monotonic() - t0:.2f} s: {e}", flush=True)
        sys.exit(3)
    except KeyboardInterrupt:
        print(f"KeyboardInterrupt after {time.monotonic() - t0:.2f} s", flush=True)
        sys.exit(4)
    print(f"ran {len(res.t)} samples in {time.monotonic() - t0:.2f} s", flush=True)
    """
)

CAP = int(1.5 * 2**30)  # a short run maps about 0.5 GB


def long_run(t_end: float, record_every: int = 1, cap: int = CAP, timeout: float = 120.0):
    p = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(t_end), str(record_every), str(cap)],
        capture_output=True, text=True, timeout=timeout, env=dict(os.environ),
    )  # fmt: skip
    return p.returncode, p.stdout, p.stderr


def test_a_run_beyond_memory_is_the_memory_error_at_once():
    """Class 1: ClosedLoop.run(1e9) under a 1.5 GB cap raises the library's memory error (a
    SimulationError saying how much memory the run needs), before it allocates: no abort."""
    code, out, err = long_run(1e9, timeout=60.0)
    assert code == 3, f"exit {code} (-6: abort); stdout {out[-300:]!r}; stderr {err[-500:]!r}"
    line = out.strip().splitlines()[-1]
    assert "memory" in line.lower() and any(
        u in line for u in ("GB", "MB", "bytes", "GiB", "TiB")
    ), line
    assert float(line.split("after ")[1].split(" s")[0]) < 1.0, line


def test_a_long_run_that_does_not_fit_ends_with_the_memory_error_not_an_abort():
    """Class 1: 300 s at 0.1 ms recorded at every step (3.3 GB at 11 MB per simulated second)
    under the 1.5 GB cap: it either fits (streamed, decimated) and runs, or it is the memory
    error; never the allocator's abort (SIGABRT, -6 here, 134 from a shell)."""
    code, out, err = long_run(300.0, timeout=120.0)
    assert code in (0, 3), f"exit {code} (-6: abort); stdout {out[-300:]!r}; stderr {err[-500:]!r}"
    if code == 3:
        assert "memory" in out.lower(), out


@pytest.mark.parametrize("t_end, record_every", [(60.0, 1), (600.0, 1000)])
def test_sigint_stops_a_run_within_one_second(t_end, record_every):
    """Class 5: SIGINT 0.5 s into ClosedLoop.run(t_end) raises KeyboardInterrupt within a
    second. The issue's run(60.0) takes only about 1.5 s on the development machine, so a core
    that ignores the signal passes it by ending on its own (the signal is seen at the return);
    600 s recorded every 1000th step takes about 15 s and tells the two apart."""
    p = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(t_end), str(record_every), "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert p.stdout.readline().strip() == "running", p.communicate()
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    try:
        out, err = p.communicate(timeout=30.0)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        pytest.fail("the run did not end 30 s after SIGINT")
    took = time.monotonic() - t0
    assert p.returncode == 4, f"exit {p.returncode}: {out!r} {err[-300:]!r}"
    assert took < 1.0, f"KeyboardInterrupt {took:.2f} s after SIGINT: {out.strip()}"


SCRIPT_THREADS = textwrap.dedent(
    """
    import threading
    import numpy as np
    import faultarm as fa
    from faultarm import errors
    from faultarm.design import design
    from faultarm.simulate import ClosedLoop
    robot = fa.Robot.load("paper5")
    d = design(robot, robot.configurations["operating_point"])
    x0 = np.concatenate([robot.configurations["home"], np.zeros(robot.n)])
    cl = ClosedLoop(robot, d, x0)
    out = []
    def go():
        try:
            cl.run(cl.t + 2.0)
            out.append("ok")
        except Exception as e:
            lib = isinstance(e, tuple(getattr(errors, n) for n in errors.__all__))
            out.append(f"{'library' if lib else 'foreign'} {type(e).__name__}: {e}")
    ts = [threading.Thread(target=go) for _ in range(2)]
    [t.start() for t in ts]
    [t.join() for t in ts]
    print("\\n".join(out))
    """
)


def test_one_closed_loop_run_from_two_threads_is_refused_clearly():
    """Class 12: the second concurrent run of one ClosedLoop is either serialized or refused
    with a library error that says so, not "Already borrowed"."""
    p = subprocess.run([sys.executable, "-c", SCRIPT_THREADS], capture_output=True, text=True,
                       timeout=120)  # fmt: skip
    assert p.returncode == 0, p.stderr[-800:]
    lines = p.stdout.strip().splitlines()
    assert len(lines) == 2 and "ok" in lines, lines
    other = [ln for ln in lines if ln != "ok"]
    for ln in other:
        assert ln.startswith("library") and "borrowed" not in ln.lower(), ln


# ------------------------------------------------------------------------------ pickling
@pytest.mark.parametrize("name", errors.__all__)
def test_every_library_error_pickles_with_its_message(name):
    """Class 8: every public exception pickles with its message (a worker's error reaches the
    parent process as itself, not as a PicklingError)."""
    cls = getattr(errors, name)
    e = cls("robot.toml: line 3: joint 2: mass: must be positive, got -1")
    back = pickle.loads(pickle.dumps(e))
    assert type(back) is cls and str(back) == str(e)


def _raise_in_worker(name):
    from faultarm import errors as err

    raise getattr(err, name)(f"{name} from a worker")


def test_library_errors_cross_a_process_pool():
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=1) as ex:
        for name in errors.__all__:
            fut = ex.submit(_raise_in_worker, name)
            with pytest.raises(getattr(errors, name), match=f"{name} from a worker"):
                fut.result(timeout=60)


# --------------------------------------------------------------------- controllability
_SCALES = st.sampled_from([1e-3, 1e-2, 0.1, 10.0, 100.0, 1e3])
_MOTOR = ("rotor_inertia", "viscous_friction", "gear_ratio", "torque_constant")


@settings(max_examples=examples("design"))
@given(key=st.sampled_from(_MOTOR + ("mass",)), scale=_SCALES, joint=st.integers(0, 4))
def test_stiff_or_badly_scaled_arms_are_controllable(key, scale, joint):
    """Class 3: a fully actuated arm is controllable, however stiff or badly scaled: a motor or
    link parameter of one joint scaled by 1e-3 ... 1e3 never makes design() answer "not
    controllable" (it may refuse the step for a dynamics too fast for it, with a DesignError
    that says so)."""
    d = faultarm.Robot.load("paper5").to_dict()
    table = "link" if key == "mass" else "motor"
    d["joints"][joint][table][key] *= scale
    case = f"joints[{joint}].{table}.{key} x {scale:g}"
    try:
        robot = faultarm.Robot.from_dict(d)
    except errors.RobotFileError:
        check.record("test_stiff_or_badly_scaled_arms_are_controllable", case, [])
        return
    ans = pool().run(
        {"op": "api", "call": "design_of", "args": {"robot": robot.to_dict()}}, TIMEOUT_S
    )
    v = check.library_violations(ans, file=None, names=None, must_refuse=None, long_ok=False)
    if ans.get("status") == "raised" and "controllab" in ans["message"].lower():
        v.append(("valid arm refused", ans["message"][:200]))
    check.record("test_stiff_or_badly_scaled_arms_are_controllable", case, v)
