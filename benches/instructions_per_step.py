"""Instructions per closed-loop step of the paper's scenario, counted by valgrind's callgrind.

Wall time on a shared machine drifts by several per cent; an instruction count does not: for
the same build and inputs it is the same on every run, whatever else the machine does. This
script runs the scenario of ``bench_closed_loop.py`` (paper5, default encoders, +5 V saturation
of joint 3 at 3 s, Luenberger residual, dt = 1e-4 s) under callgrind for two horizons, and
divides the difference of the counts by the difference of the step counts: what is left is the
loop, without the setup (Python start, design, configuration). It prints the Rust core's
instructions per step and their split over its functions (self cost: what each function
executes outside the functions it calls; inlined code counts in its caller). The core's counts
are the same on every run; the whole process's differ by some per cent (Python's own work
varies from run to run), so that total is printed for scale only.

    python benches/instructions_per_step.py [--horizons 0.1 0.3]

Needs valgrind (Debian's ``valgrind``); a run takes a minute or two. Divide the wall time per
step of ``bench_closed_loop.py`` by the figure here for instructions per nanosecond.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

import numpy as np
from bench_closed_loop import DT, faultarm_run  # the scenario, as that bench runs it

import faultarm
from faultarm.design import design
from faultarm.simulate import Residuals, Sensors


def run_scenario(horizon: float) -> None:
    """The scenario's loop for `horizon` seconds (the child run under callgrind)."""
    robot = faultarm.Robot.load("paper5")
    q_e = robot.configurations["operating_point"]
    x0 = np.concatenate([robot.configurations["home"], np.zeros(robot.n)])
    d = design(robot, q_e, dt=DT)
    faultarm_run(robot, d, x0, horizon, Sensors.encoders(robot), Residuals())


def callgrind(horizon: float, out: str) -> int:
    """Instructions of the whole child process for `horizon`; the profile goes to `out`."""
    # no spinning BLAS threads in the count, the same string hashes on every run
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONHASHSEED="0")
    cmd = [
        "valgrind",
        "--tool=callgrind",
        f"--callgrind-out-file={out}",
        sys.executable,
        __file__,
        "--child",
        str(horizon),
    ]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    m = re.search(r"Collected\s*:\s*(\d+)", done.stderr)
    if m is None:
        raise RuntimeError(f"no instruction count in callgrind's output:\n{done.stderr[-2000:]}")
    return int(m.group(1))


def core_functions(profile: str) -> dict[str, int]:
    """Self instruction counts of the Rust core's functions in a callgrind profile."""
    text = subprocess.run(
        ["callgrind_annotate", "--threshold=100", "--auto=no", profile],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    counts: dict[str, int] = {}
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+)\s+\([^)]*\)\s+[^:\s]*:(.+?)\s+\[.*/_core\.abi3\.so\]", line)
        if m:
            name = m.group(2)
            counts[name] = counts.get(name, 0) + int(m.group(1).replace(",", ""))
    return counts


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--horizons", type=float, nargs=2, default=(0.1, 0.3), metavar=("T1", "T2"))
    p.add_argument("--child", type=float, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child is not None:
        run_scenario(args.child)
        return
    if shutil.which("valgrind") is None:
        sys.exit("instructions_per_step.py needs valgrind (apt-get install valgrind)")
    t1, t2 = sorted(args.horizons)
    steps = round((t2 - t1) / DT)
    with tempfile.TemporaryDirectory() as tmp:
        profiles = [os.path.join(tmp, f"callgrind.{i}") for i in (1, 2)]
        totals = [callgrind(t, f) for t, f in zip((t1, t2), profiles, strict=True)]
        split = [core_functions(f) for f in profiles]
    rows = sorted(((split[1][k] - split[0].get(k, 0)) / steps, k) for k in split[1])
    print(f"paper scenario, dt = {DT} s: {t1} s and {t2} s under callgrind ({steps} steps apart)")
    print(f"Rust core, instructions per closed-loop step: {sum(r for r, _ in rows):.0f}")
    for per_step, name in reversed(rows):
        if per_step >= 1:
            print(f"  {per_step:8.0f}  {name}")
    print(f"whole process (for scale): {(totals[1] - totals[0]) / steps:.0f} per step")


if __name__ == "__main__":
    main()
