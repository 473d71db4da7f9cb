"""How a replayed lap's outcome depends on details finer than its late cycles.

usage: python scripts/lap_sensitivity.py RUN REPLAY.yaml [--controller NAME] [--variants N]
       [--last CYCLE]

RUN is a run-robot folder, REPLAY.yaml the config `afvsc identify RUN --replay-timing --out
REPLAY.yaml` wrote for it. Runs the replay as given, then families of small perturbations of
it through the batch engine and prints, per family, how many of its variants kept the
trajectory, lost it (summary.json's `lost`) or stopped at the singular point of (18), and
the xy_e RMS of those not lost (median, range):

- uncertain flags: the cycles whose lateness the log cannot show (identify gives them their
  nearest informative neighbour's flag) all on time, all late, or drawn at random;
- one flag: each of the first cycles' flags (to --last) flipped alone;
- start pose: q_e(0) moved by up to half a SIP unit (0.29 mm, 0.77 mrad) at random, and
  by a fifth of that;
- pose rounding off, command rounding off: the reported pose, or VEL/RVEL, unrounded.
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from afvsc_cli.config import Experiment, parse_experiment
from afvsc_cli.model.identification import timing_under, velocity_handling
from afvsc_cli.robot.run_log import read_velocity_log
from afvsc_cli.sim.batch import simulate_batch

SIP_XY, SIP_TH = 0.0005813, 2 * np.pi / 4096


def _experiment(data: dict[str, Any], controller: str) -> Experiment:
    return parse_experiment(data, "variant").for_controller(controller)


def _outcomes(variants: list[dict[str, Any]], controller: str) -> tuple[np.ndarray, ...]:
    """Each variant through the batch engine (given late cycles make each its own batch):
    per variant lost, failed (the run stopped, e.g. at the singular x_e of (18)), xy_e RMS."""
    results = [simulate_batch([_experiment(v, controller)]) for v in variants]
    lost = np.array([r.metrics["lost"][0] > 0.5 for r in results])
    failed = np.array([bool(r.failed[0]) for r in results])
    return lost, failed, np.array([r.metrics["rms_xy_e"][0] for r in results])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("replay", type=Path)
    ap.add_argument("--controller", default="afvsc")
    ap.add_argument("--variants", type=int, default=20)
    ap.add_argument("--last", type=int, default=40, help="last cycle whose flag is flipped")
    args = ap.parse_args()
    base = yaml.safe_load(args.replay.read_text())
    timing = base["realistic"]["firmware"]["timing"]
    given = set(timing["late_cycles"])
    log, _ = read_velocity_log(args.run)
    fw = parse_experiment(base, str(args.replay)).realistic.firmware
    params = velocity_handling(fw, base["sampling"]["command_delay"])
    replayed = timing_under([log], params)[0]
    informative = set(replayed.late_cycles) | set(replayed.on_time_cycles)
    n = log.rows
    uncertain = [c for c in range(n) if c not in informative]
    rng = np.random.default_rng(0)

    def with_flags(flags: set[int]) -> dict[str, Any]:
        v = copy.deepcopy(base)
        v["realistic"]["firmware"]["timing"]["late_cycles"] = sorted(flags)
        return v

    families: dict[str, list[dict[str, Any]]] = {"as replayed": [base]}
    families["uncertain flags all on time"] = [with_flags(given - set(uncertain))]
    families["uncertain flags all late"] = [with_flags(given | set(uncertain))]
    families["uncertain flags drawn"] = [
        with_flags((given - set(uncertain)) | {c for c in uncertain if rng.random() < 0.5})
        for _ in range(args.variants)
    ]
    families[f"one flag of cycles 0-{args.last} flipped"] = [
        with_flags(given ^ {c}) for c in range(args.last + 1)
    ]
    starts = []
    for _ in range(args.variants):
        v = copy.deepcopy(base)
        e = [float(x) for x in parse_experiment(base, "base").trajectory.initial_error]
        d = rng.uniform(-0.5, 0.5, 3) * (SIP_XY, SIP_XY, SIP_TH)
        v["trajectory"]["initial_error"] = [e[i] + float(d[i]) for i in range(3)]
        starts.append(v)
    families["start pose within half a SIP unit"] = starts
    tenth = copy.deepcopy(starts)
    for v, w in zip(tenth, starts):
        e0 = parse_experiment(base, "base").trajectory.initial_error
        v["trajectory"]["initial_error"] = [
            float(e0[i]) + 0.2 * (w["trajectory"]["initial_error"][i] - float(e0[i]))
            for i in range(3)
        ]
    families["start pose within a tenth of a SIP unit"] = tenth
    unrounded = copy.deepcopy(base)
    unrounded["realistic"]["firmware"]["odometry"]["quantise"] = False
    families["reported pose unrounded"] = [unrounded]
    raw = copy.deepcopy(base)
    raw["realistic"]["quantise_commands"] = False
    families["commands unrounded"] = [raw]
    print(f"{args.run}: {args.controller}, {len(informative)} informative cycles, "
          f"{len(uncertain)} uncertain of {n}")  # fmt: skip
    print("| perturbation | variants | not lost | lost | stopped singular (18) | "
          "xy_e RMS [m] of those not lost |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for name, variants in families.items():
        lost, failed, rms = _outcomes(variants, args.controller)
        ok = ~lost & ~failed
        shown = "-"
        if ok.any():
            shown = f"{np.median(rms[ok]):.3f} [{np.min(rms[ok]):.3f}, {np.max(rms[ok]):.3f}]"
        print(f"| {name} | {len(variants)} | {int(ok.sum())} | {int(lost.sum())} | "
              f"{int(failed.sum())} | {shown} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
