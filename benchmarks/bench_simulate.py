"""Speed of the single-run simulator: one 50 s run (10,000 steps) per controller.

Run: python benchmarks/bench_simulate.py [CONFIG]. Prints wall time per run (best and
median of 7), integration steps per second, and the time of one control-law evaluation
against the control period (5 ms in the ideal scenario, 100 ms in the realistic one).
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from afvsc_cli.config import load_experiment
from afvsc_cli.control.registry import build_controller
from afvsc_cli.sim.simulator import simulate

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    exp = load_experiment(sys.argv[1] if len(sys.argv) > 1 else ROOT / "configs" / "eight.yaml")
    print(
        f"{'controller':<12}{'steps':>8}{'best s':>10}{'median s':>10}{'steps/s':>12}{'law us':>9}{'% of dt':>9}"
    )
    for c in exp.controllers:
        run = exp.for_controller(c.name)
        walls = []
        for _ in range(7):
            t0 = time.perf_counter()
            result = simulate(run)
            walls.append(time.perf_counter() - t0)
        ctrl = build_controller(c)
        state = ctrl.initial_state()
        n = 20000
        t0 = time.perf_counter()
        for _ in range(n):
            _, state = ctrl.step(state, 0.01, 0.02, 0.03, 0.3, 0.1, run.control_period)
        law = (time.perf_counter() - t0) / n
        steps = len(result.data) * run.substeps
        print(f"{c.name:<12}{steps:>8}{min(walls):>10.4f}{statistics.median(walls):>10.4f}"
              f"{steps / min(walls):>12.0f}{law * 1e6:>9.2f}{100 * law / run.control_period:>8.3f}%")  # fmt: skip


if __name__ == "__main__":
    main()
