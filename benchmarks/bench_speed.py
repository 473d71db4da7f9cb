"""Whole-command speed: studies at batch speed, the main job and start-up, each beside a
reference measured in the same invocation.

Run: python benchmarks/bench_speed.py [--runs N] [--repeat R] [--skip-tune]. Every figure is
one `afvsc` process timed from start to exit (wall, CPU, peak resident memory from the
kernel's accounting of that process):

- `afvsc sweep configs/eight-realistic.yaml --controller afvsc --seeds N` (the batch
  engine) against the same sweep on the single-run path (`--engine single`, fewer seeds),
  as time per run;
- the same for configs/eight.yaml (the ideal scenario), AFVSC and VSC;
- `afvsc tune` on the realistic scenario (AFVSC with projection, 3 gains, 4 seeds), per run;
- `afvsc simulate configs/eight.yaml`, `afvsc --help` and a one-line config error against
  `python -c "import numpy"` (median of R alternating runs).

The ratios survive a busy machine better than the times; the targets are those of a 2-core
laptop. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
AFVSC = [sys.executable, "-m", "afvsc_cli"]


def timed(cmd: list[str]) -> dict[str, float]:
    """Wall and CPU seconds and peak resident MB of one process, from start to exit."""
    started = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - started
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode() if proc.stderr else ""
    if proc.stderr:
        proc.stderr.close()
    return {
        "wall": wall,
        "cpu": usage.ru_utime + usage.ru_stime,
        "rss_mb": usage.ru_maxrss / 1024,  # Linux: kB
        "code": proc.returncode,
        "stderr": err,  # type: ignore[dict-item]
    }


def check(result: dict[str, float], code: int = 0) -> dict[str, float]:
    if result["code"] != code:
        sys.exit(f"unexpected exit {result['code']}: {result['stderr']}")
    return result


def median_pair(a: list[str], b: list[str], repeat: int, code: int = 0) -> tuple[dict, dict]:
    """A and B alternately, `repeat` times each; medians of wall and CPU."""
    runs_a, runs_b = [], []
    timed(a), timed(b)  # warm-up (file cache)
    for _ in range(repeat):
        runs_a.append(check(timed(a), code))
        runs_b.append(check(timed(b)))

    def med(runs: list[dict]) -> dict[str, float]:
        return {k: statistics.median(r[k] for r in runs) for k in ("wall", "cpu", "rss_mb")}

    return med(runs_a), med(runs_b)


def sweep(config: str, controller: str, seeds: int, out: Path, engine: str = "auto") -> dict:
    cmd = [*AFVSC, "sweep", config, "--controller", controller, "--seeds", str(seeds)]
    cmd += ["--engine", engine, "--out", str(out), "--force", "--name", f"bench-{engine}"]
    return check(timed(cmd))


def row(figure: str, value: str, target: str, reference: str, ratio: str) -> str:
    return f"| {figure} | {value} | {target} | {reference} | {ratio} |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000, help="runs of each batch sweep")
    ap.add_argument("--single-runs", type=int, default=30, help="runs of each reference sweep")
    ap.add_argument("--repeat", type=int, default=5, help="alternating runs of start-up figures")
    ap.add_argument("--skip-tune", action="store_true")
    args = ap.parse_args()
    n, m = args.runs, args.single_runs
    lines = [
        "| figure | measured (wall; CPU) | target | reference (same invocation) | ratio |",
        "|---|---|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        studies = [
            ("configs/eight-realistic.yaml", "afvsc", "<= 10 s"),
            ("configs/eight.yaml", "afvsc", "<= 5 s"),
            ("configs/eight.yaml", "vsc", "<= 5 s"),
        ]
        per_single_run: dict[str, float] = {}
        for config, controller, target in studies:
            batch = sweep(config, controller, n, out)
            single = sweep(config, controller, m, out, "single")
            per_batch, per_single = batch["wall"] / n, single["wall"] / m
            per_single_run.setdefault(config, per_single)
            lines.append(row(
                f"`afvsc sweep {config} --controller {controller} --seeds {n}`",
                f"{batch['wall']:.2f} s; {batch['cpu']:.2f} s ({1000 * per_batch:.2f} ms/run), "
                f"{batch['rss_mb']:.0f} MB peak",
                target if n == 1000 else f"{target} for 1,000",
                f"`--engine single --seeds {m}`: {single['wall']:.2f} s ({1000 * per_single:.0f} ms/run)",
                f"{per_single / per_batch:.0f}x faster per run",
            ))  # fmt: skip
        if not args.skip_tune:
            cmd = [*AFVSC, "tune", "configs/eight-windup.yaml", "--controller", "afvsc_projection",
                   "--bound", "k[0]=0.05:1", "--bound", "beta_max[0]=0.02:0.5",
                   "--bound", "beta_max[1]=0.05:1", "--seeds", "4", "--maxiter", "5",
                   "--popsize", "5", "--out", str(out), "--force"]  # fmt: skip
            t = check(timed(cmd))
            doc = json.loads((out / "eight-windup/tune/afvsc_projection/tune.json").read_text())
            runs, single = doc["runs"], per_single_run["configs/eight-realistic.yaml"]
            lines.append(row(
                "`afvsc tune configs/eight-windup.yaml --controller afvsc_projection` (3 gains, "
                "popsize 5, maxiter 5, `--seeds 4`, realistic)",
                f"{t['wall']:.1f} s; {t['cpu']:.1f} s for {runs} runs "
                f"({1000 * t['wall'] / runs:.1f} ms/run)",
                "-", f"the realistic single-run path above: {1000 * single:.0f} ms/run",
                f"{single * runs / t['wall']:.0f}x faster per run",
            ))  # fmt: skip
        numpy = [sys.executable, "-c", "import numpy"]
        bad = out / "bad.yaml"
        bad.write_text("name: x\nsampling: {dt: -1}\n")
        jobs = [
            ("`afvsc simulate configs/eight.yaml` (2 runs, files written)", "<= 1.0 s",
             [*AFVSC, "simulate", "configs/eight.yaml", "--out", str(out), "--force"], 0),
            ("`afvsc --help`", "<= 0.3 s", [*AFVSC, "--help"], 0),
            ("`afvsc simulate bad.yaml` (a config error)", "<= 0.3 s",
             [*AFVSC, "simulate", str(bad)], 2),
        ]  # fmt: skip
        for figure, target, cmd, code in jobs:
            a, b = median_pair(cmd, numpy, args.repeat, code)
            lines.append(row(
                figure, f"{a['wall']:.3f} s; {a['cpu']:.3f} s", target,
                f"`python -c \"import numpy\"`: {b['wall']:.3f} s; {b['cpu']:.3f} s",
                f"{a['wall'] / b['wall']:.1f}x (CPU {a['cpu'] / b['cpu']:.1f}x)",
            ))  # fmt: skip
    print("\n".join(lines))


if __name__ == "__main__":
    main()
