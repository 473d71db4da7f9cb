"""The single-run path of this checkout against an earlier commit, measured side by side.

Run: python benchmarks/bench_against.py REV [--config configs/eight.yaml] [--rounds 9]
(REV: any git revision, e.g. the commit before a change to the run loop). REV's source
tree is exported with `git archive` into a temporary folder and imported from there
(PYTHONPATH) by this same interpreter and its packages, so the two sides differ in the
project's code only. Each side runs in its own processes, the two alternating round by
round (A B A B ...) so that a drift in the machine's speed reaches both:

- in-process: the CPU time (time.process_time) of `simulate()` for each controller of
  CONFIG, the best of `--repeat` calls after one warm-up call, per round;
- whole process: the CPU time (user + system, from the kernel's accounting) of
  `afvsc simulate CONFIG` from start to exit, files written, per round.

Prints each figure's median over the rounds for both sides and the median of the round by
round ratios this/REV (below 1: this checkout is faster). CONFIG is read from each side's
own tree.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# Runs in a side's own process: the best CPU time of simulate() per controller, as JSON.
IN_PROCESS = """
import json, sys, time
from afvsc_cli.config import load_experiment
from afvsc_cli.sim.simulator import simulate
exp, repeat = load_experiment(sys.argv[1]), int(sys.argv[2])
best = {}
for c in exp.controllers:
    run = exp.for_controller(c.name)
    simulate(run)
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        simulate(run)
        times.append(time.process_time() - t0)
    best[c.name] = min(times)
print(json.dumps(best))
"""


def export(rev: str, into: Path) -> Path:
    """REV's tracked files, as `git archive` gives them, extracted under `into`."""
    archive = into / "tree.tar"
    try:
        subprocess.run(
            ["git", "-C", str(ROOT), "archive", "--format=tar", "-o", str(archive), rev],
            check=True,
            capture_output=True,
            text=True,
        )
    except subprocess.CalledProcessError as exc:
        sys.exit(f"bench_against: git archive {rev}: {exc.stderr.strip()}")
    tree = into / "tree"
    with tarfile.open(archive) as tar:
        tar.extractall(tree, filter="data")
    return tree


def in_process(tree: Path, config: str, repeat: int) -> dict[str, float]:
    out = subprocess.run(
        [sys.executable, "-c", IN_PROCESS, config, str(repeat)],
        cwd=tree,
        env={**os.environ, "PYTHONPATH": str(tree)},
        check=True,
        capture_output=True,
        text=True,
    )
    result: dict[str, float] = json.loads(out.stdout)
    return result


def whole_process(tree: Path, config: str, out: Path) -> float:
    """CPU seconds of one `afvsc simulate` process, from start to exit."""
    cmd = [sys.executable, "-m", "afvsc_cli", "simulate", config, "--out", str(out), "--force"]
    env = {**os.environ, "PYTHONPATH": str(tree)}
    proc = subprocess.Popen(cmd, cwd=tree, env=env, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"bench_against: {' '.join(cmd[1:])} failed in {tree}")
    return usage.ru_utime + usage.ru_stime


def report(name: str, this: list[float], ref: list[float], unit: float = 1e3) -> str:
    ratios = [a / b for a, b in zip(this, ref)]
    return (
        f"| {name} | {unit * statistics.median(this):.1f} | {unit * statistics.median(ref):.1f}"
        f" | {statistics.median(ratios):.3f} | {min(ratios):.3f} - {max(ratios):.3f} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev", help="the git revision to measure against")
    ap.add_argument("--config", default="configs/eight.yaml")
    ap.add_argument("--rounds", type=int, default=9, help="alternating rounds (A B) of each")
    ap.add_argument("--repeat", type=int, default=5, help="simulate() calls per round")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        sides = {"this": ROOT, args.rev: export(args.rev, tmp_path)}
        for tree in sides.values():
            if not (tree / args.config).is_file():
                sys.exit(f"bench_against: {args.config}: no such file in {tree}")
        runs: dict[str, dict[str, list[float]]] = {side: {} for side in sides}
        for _ in range(args.rounds):
            for side, tree in sides.items():
                best = in_process(tree, args.config, args.repeat)
                best["afvsc simulate (whole process)"] = whole_process(
                    tree, args.config, tmp_path / "runs"
                )
                for figure, seconds in best.items():
                    runs[side].setdefault(figure, []).append(seconds)
    this, ref = runs["this"], runs[args.rev]
    print(f"{args.config}, {args.rounds} rounds; CPU ms, medians; ratio this/{args.rev}\n")
    print(f"| figure | this | {args.rev} | ratio (median) | ratio (min - max) |")
    print("|---|---|---|---|---|")
    for figure in this:
        label = figure if "whole" in figure else f"simulate(), controller {figure}"
        print(report(label, this[figure], ref[figure]))


if __name__ == "__main__":
    main()
