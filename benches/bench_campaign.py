"""Campaign throughput on this machine: simulated seconds per wall second and scenarios per
second, on 1 and 2 rayon threads, the speed-up, and the extrapolated time of the issue's
target campaign (1,000 scenarios of 5 s at 0.1 ms steps).

    python benches/bench_campaign.py                 # 24 scenarios of 5 s, 3 repeats
    python benches/bench_campaign.py --scenarios 8 --repeats 1   # quick look

The scenarios are the example campaign's mix (every fault model on every joint, onsets in
the motion and at rest, fault-free runs), each run to 5 s through ``faultarm._core.run_batch``
exactly as :func:`faultarm.campaign.run_campaign` calls it (no time series: the core keeps
each run's events and residual peaks as it goes; runs step four at a time, their dynamics in
SIMD lanes). Medians over the repeats, 1 and 2 threads
interleaved; on a shared machine the other processes' load shows in the numbers, so the load
average is printed with them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from faultarm.campaign import CampaignSpec, run_campaign
from faultarm.fdi import calibrate_thresholds


def jobs(spec: CampaignSpec, count: int):
    scen = spec.scenarios()
    step = max(1, len(scen) // count)
    return [(s.faults(), s.seed) for s in scen[::step][:count]]


def time_batch(setup, runs, t_end, thr, threads, repeats=3):
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        setup.run_batch(runs, t_end, thresholds=thr, threads=threads)
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls), walls


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--scenarios", type=int, default=24)
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--target", type=int, default=1000, help="scenarios of the target campaign")
    args = ap.parse_args()

    spec = CampaignSpec(duration=args.duration, repeats=2, fault_free_runs=10)
    setup = spec.setup()
    thr = calibrate_thresholds(setup, n_runs=4, t_end=args.duration).for_decision()
    runs = jobs(spec, args.scenarios)
    sim_s = len(runs) * args.duration
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} at start")
    print(
        f"{len(runs)} scenarios x {args.duration:g} s at dt = {setup.dt:g} s ({sim_s:g} simulated s)"
    )
    # 1 and 2 threads interleaved, so that a change of the machine's load hits both
    walls_by = {1: [], 2: []}
    for _ in range(args.repeats):
        for threads in (1, 2):
            walls_by[threads] += time_batch(setup, runs, args.duration, thr, threads, repeats=1)[1]
    res = {}
    for threads in (1, 2):
        walls = walls_by[threads]
        wall = res[threads] = statistics.median(walls)
        print(
            f"  {threads} thread{'s' if threads > 1 else ' '}: {wall:7.2f} s wall (median of "
            f"{', '.join(f'{w:.2f}' for w in walls)}) -> {sim_s / wall:6.1f} simulated s / s, "
            f"{len(runs) / wall:5.2f} scenarios / s"
        )
    speedup = res[1] / res[2]
    per_run = res[2] / len(runs)
    target = args.target * per_run * 5.0 / args.duration
    print(f"  rayon speed-up 2 vs 1 thread: {speedup:.2f}x")
    print(
        f"  extrapolated: {args.target} scenarios of 5 s on 2 threads: {target:.0f} s "
        f"({'meets' if target < 60 else 'misses'} the 60 s target; extrapolated from "
        f"{len(runs)} scenarios, not measured)"
    )
    # end to end: calibration, chunking, Python reduction
    small = CampaignSpec(duration=args.duration, fault_free_runs=4, calibration_runs=4,
                         fault_models=("sensor_offset", "amplifier_saturation"), joints=(1, 3, 5))  # fmt: skip
    t0 = time.perf_counter()
    r = run_campaign(small, progress=False)
    wall = time.perf_counter() - t0
    n = len(r.runs) + small.calibration_runs
    print(
        f"  run_campaign end to end: {n} runs of {args.duration:g} s (calibration included) in "
        f"{wall:.2f} s -> {n * args.duration / wall:.1f} simulated s / s"
    )
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
