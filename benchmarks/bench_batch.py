"""Monte Carlo at scale: 1,000 runs of each controller of the eight, 10,000 steps each.

Run: python benchmarks/bench_batch.py [--runs N] [--workers K] [CONFIG]. Each run draws its
initial error, body mass and inertia and the firmware PD gains (+-20%) from
numpy.random.default_rng(seed), as `afvsc sweep --seeds N` does. Prints the wall time in this
process (the batch engine), per controller and for all runs in one call, and for all runs
on K local worker processes (spawned afresh: their start-up is included), the peak memory,
and the RMS statistics (which must agree between executors).
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path

import numpy as np

from afvsc_cli.config import load_experiment
from afvsc_cli.studies.executors import InProcess, ProcessPool, evaluate
from afvsc_cli.studies.sweep import build_spec, variants

ROOT = Path(__file__).resolve().parents[1]
DRAWS = [
    "trajectory.initial_error[0]~uniform(-0.1, 0.3)",  # x_e(0) > -1/6: clear of (18)'s singularity
    "trajectory.initial_error[1]~uniform(-0.3, 0.3)",
    "trajectory.initial_error[2]~uniform(-0.785, 0.785)",
    "robot.mass~uniform(120, 220)",  # PowerBot with up to 100 kg payload
    "robot.inertia~uniform(15, 25)",
    "plant.kp_v~uniform(32, 48)",
    "plant.kp_omega~uniform(32, 48)",
    "plant.kd_v~uniform(16, 24)",
    "plant.kd_omega~uniform(16, 24)",
]


def _peak_mb(who: int) -> float:
    return resource.getrusage(who).ru_maxrss / 1024  # Linux: kB


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default=str(ROOT / "configs" / "eight.yaml"))
    ap.add_argument("--runs", type=int, default=1000, help="runs per controller")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (0: skip)")
    args = ap.parse_args()
    exp = load_experiment(args.config)
    rss0 = _peak_mb(resource.RUSAGE_SELF)
    t0 = time.perf_counter()
    spec = build_spec(args.config, None, DRAWS, args.runs)
    runs = variants(exp, spec, args.config)
    build = time.perf_counter() - t0
    names = [c.name for c in exp.controllers]
    steps = runs[0].experiment.sampling.steps
    print(f"{len(runs)} runs ({args.runs} per controller) x {steps} steps; "
          f"building and validating the variants: {build:.2f} s")  # fmt: skip
    head = f"{'executor':<14}{'controller':<12}{'runs':>6}{'wall s':>9}{'us/run-step':>13}"
    print(head + f"{'RMS xy_e mean':>15}{'sd':>9}{'RMS th_e mean':>15}{'failed':>8}")
    results = {}

    def measure(label: str, executor: object, name: str | None) -> None:
        picked = [v for v in runs if name is None or v.controller == name]
        t0 = time.perf_counter()
        outcomes, _ = evaluate([v.experiment for v in picked], executor)  # type: ignore[arg-type]
        wall = time.perf_counter() - t0
        results[label, name] = [o.metrics for o in outcomes]
        ok = [o for o in outcomes if o.status == "completed"]
        xy = np.array([o.metrics["rms_xy_e"] for o in ok])
        th = np.array([o.metrics["rms_theta_e"] for o in ok])
        print(f"{label:<14}{name or 'both':<12}{len(picked):>6}{wall:>9.2f}"
              f"{1e6 * wall / (len(picked) * steps):>13.3f}{xy.mean():>15.5f}{xy.std():>9.5f}"
              f"{th.mean():>15.5f}{len(picked) - len(ok):>8}")  # fmt: skip

    for name in names:
        measure("in-process", InProcess(), name)
    measure("in-process", InProcess(), None)
    if args.workers > 0:
        label = f"{args.workers} workers"
        measure(label, ProcessPool(args.workers), None)
        same = results["in-process", None] == results[label, None]
        print(f"{label} and in-process agree bit for bit: {same}")
    print(f"peak RSS: this process {_peak_mb(resource.RUSAGE_SELF):.0f} MB "
          f"(at start {rss0:.0f} MB), largest worker {_peak_mb(resource.RUSAGE_CHILDREN):.0f} MB")  # fmt: skip


if __name__ == "__main__":
    main()
