"""The process the hostile cases run in (started by :mod:`hostile.workers`, never imported by the
tests): it reads one JSON request per line on stdin, runs it, and answers one JSON line.

A case that crashes the process (an abort, a segfault) or hangs takes only this process with it;
the pool sees it, reports it, and starts a new one. The address space is capped
(``HOSTILE_RLIMIT_AS``), so an unbounded allocation fails here instead of swamping the machine.

Requests: ``{"op": "load" | "run" | "cli" | "api", ...}``; answers ``{"status": "ok", ...}``,
``{"status": "raised", "type", "module", "library", "message", "traceback"}`` or
``{"status": "interrupted"}`` (SIGINT while running).
"""

from __future__ import annotations

import json
import os
import resource
import sys
import traceback
from pathlib import Path

_cap = int(os.environ.get("HOSTILE_RLIMIT_AS", "0"))
if _cap:
    resource.setrlimit(resource.RLIMIT_AS, (_cap, _cap))

# the answers go to the real stdout; whatever the library prints goes to stderr
_proto = os.fdopen(os.dup(1), "w", buffering=1)
os.dup2(2, 1)
sys.stdout = sys.stderr

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import faultarm  # noqa: E402
from faultarm import errors  # noqa: E402

LIBRARY = tuple(getattr(errors, n) for n in errors.__all__)
sys.path.insert(0, str(Path(__file__).parents[1]))  # tests/, for hostile.values
from hostile import values  # noqa: E402


def _raised(e: BaseException) -> dict:
    try:
        return _describe(e)
    except MemoryError:  # the case left no memory to format its traceback in
        return {"status": "raised", "type": type(e).__name__, "module": type(e).__module__,
                "library": isinstance(e, LIBRARY), "value_error": isinstance(e, ValueError),
                "message": "", "traceback": type(e).__name__}  # fmt: skip


def _describe(e: BaseException) -> dict:
    return {
        "status": "raised",
        "type": type(e).__name__,
        "module": type(e).__module__,
        "library": isinstance(e, LIBRARY),
        "value_error": isinstance(e, ValueError),
        "message": str(e),
        "traceback": "".join(traceback.format_exception(e))[-4000:],
    }


def op_load(req: dict) -> dict:
    fmt, path = req["format"], req["path"]
    if fmt == "robot":
        r = faultarm.Robot.load(path)
        return {"status": "ok", "loaded": r.n}
    if fmt == "scenario":
        from faultarm.scenario import Scenario

        Scenario.from_toml(path)
        return {"status": "ok"}
    if fmt == "campaign":
        from faultarm.campaign import load_campaign_spec

        load_campaign_spec(path)
        return {"status": "ok"}
    if fmt == "fmeca":
        from faultarm.fmeca import load_fmeca

        chart = load_fmeca(path)
        chart.to_markdown()
        chart.to_csv()
        return {"status": "ok"}
    raise ValueError(fmt)


def op_run(req: dict) -> dict:
    """Load and run through the library: a scenario simulated, a campaign run."""
    fmt, path = req["format"], req["path"]
    if fmt == "scenario":
        import numpy as np

        from faultarm.scenario import Scenario, run_scenario

        res = run_scenario(Scenario.from_toml(path))
        arrays = ("q", "qd", "r_luenberger", "r_momentum", "r_innovation", "r_bank")
        bad = [
            a for a in arrays
            if getattr(res, a, None) is not None and not np.all(np.isfinite(getattr(res, a)))
        ]  # fmt: skip
        return {"status": "ok", "not_finite": bad, "stop_reason": getattr(res, "stop_reason", None)}
    if fmt == "campaign":
        from faultarm.campaign import load_campaign_spec, run_campaign

        res = run_campaign(load_campaign_spec(path), progress=False)
        res.summary()
        return {"status": "ok", "runs": len(res.runs)}
    return op_load(req)


def op_cli(req: dict) -> dict:
    from click.testing import CliRunner

    from faultarm.cli import main

    cwd = req.get("cwd")
    old = os.getcwd()
    if cwd:
        os.chdir(cwd)
    try:
        r = CliRunner().invoke(main, req["args"], env={"COLUMNS": "200"})
    finally:
        os.chdir(old)
    exc = r.exception
    out = {
        "status": "ok",
        "exit_code": r.exit_code,
        "stdout": r.stdout[-4000:],
        # the head (a message starts with the file's name), the lines counted over all of it
        "stderr": r.stderr[:4000],
        "stderr_lines": len([ln for ln in r.stderr.splitlines() if ln.strip()]),
        "exception": None,
    }
    if exc is not None and not isinstance(exc, SystemExit):
        out["exception"] = _raised(exc)
    return out


def op_api(req: dict) -> dict:
    result = values.call(req["call"], req["args"])
    return {"status": "ok", **result}


OPS = {"load": op_load, "run": op_run, "cli": op_cli, "api": op_api}


def main() -> None:
    _proto.write(json.dumps({"status": "ready", "pid": os.getpid()}) + "\n")
    while True:
        try:
            line = sys.stdin.readline()
        except KeyboardInterrupt:  # a SIGINT that came after the case had ended
            continue
        if not line:
            return
        req = json.loads(line)
        try:
            try:
                ans = OPS[req["op"]](req)
            except KeyboardInterrupt:
                ans = {"status": "interrupted"}
            except BaseException as e:  # every escape is what is measured
                ans = _raised(e)
            _proto.write(json.dumps(ans, default=str) + "\n")
        except KeyboardInterrupt:  # a second SIGINT while answering
            _proto.write(json.dumps({"status": "interrupted"}) + "\n")


if __name__ == "__main__":
    main()
