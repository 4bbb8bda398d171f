"""Helpers of the hostile-input suite (issue 17): mutations of the shipped files
(:mod:`.mutate`, :mod:`.filespecs`, :mod:`.tomlw`), hostile API arguments (:mod:`.values`), the
worker process the cases run in (:mod:`.worker`, :mod:`.workers`) and the contract checked on each
outcome (:mod:`.check`).

Hypothesis profiles (``HYPOTHESIS_PROFILE``):

* ``ci`` (the default): derandomized (the same cases on every run), no example database, no
  shrinking (each case is one mutation already, and a failing case that hangs would be re-run
  at its timeout many times); sized so that the hostile suite takes about two minutes on two
  cores.
* ``long``: random, ten times the examples, with shrinking, for a local run.

``HOSTILE_SURVEY=1`` records violations without failing (every example is generated and the
session summary lists every class found); ``HOSTILE_REPORT=path.json`` writes every case and
its violations at the end of the session.
"""

from __future__ import annotations

import atexit
import os

from hypothesis import HealthCheck, Phase, settings

_COMMON = dict(
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    print_blob=False,
)
settings.register_profile(
    "ci",
    derandomize=True,
    database=None,
    phases=[Phase.explicit, Phase.reuse, Phase.generate],
    **_COMMON,
)
settings.register_profile("long", derandomize=False, database=None, **_COMMON)
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
settings.load_profile(PROFILE)

#: examples per test, by weight: ``examples("cli")`` in the ci profile, ten times in long
_BUDGET = {
    "ci": {"robot": 60, "fmeca": 60, "scenario": 24, "campaign": 10, "subprocess": 5,
           "api": 150, "design": 10},
    "long": {"robot": 600, "fmeca": 600, "scenario": 240, "campaign": 100, "subprocess": 50,
             "api": 1500, "design": 100},
}  # fmt: skip


def examples(weight: str) -> int:
    return _BUDGET.get(PROFILE, _BUDGET["ci"])[weight]


_pools: list = []


def pool(k: int = 0):
    """Worker ``k`` of the session (0 or 1: two cores; started on first use, closed at exit)."""
    from .workers import Pool

    while len(_pools) <= k:
        p = Pool()
        _pools.append(p)
        atexit.register(p.close)
    return _pools[k]


def run_both(first: tuple[dict, float], second: tuple[dict, float]) -> tuple[dict, dict]:
    """Two requests at once, on workers 0 and 1."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as ex:
        a = ex.submit(pool(0).run, *first)
        b = ex.submit(pool(1).run, *second)
        return a.result(), b.result()
