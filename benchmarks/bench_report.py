"""Speed of `afvsc report`: 10 runs of 10,000 rows each (target <= 15 s).

Run: python benchmarks/bench_report.py. Simulates the runs once into a temporary folder
(not timed), then times `afvsc report` on them as a user runs it (a fresh process, PNG
figures), 5 times per layout: 5 experiments x 2 controllers (5 groups, 25 figures) and
10 experiments x 1 controller (10 groups, 50 figures: the worst case for 10 runs). Prints
the least CPU time one report took (all its processes; the machine's load inflates it
little) and the wall time of each.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from afvsc_cli.config import load_experiment
from afvsc_cli.sim.run_folders import run_dir, summary_document, write_run
from afvsc_cli.sim.simulator import simulate

ROOT = Path(__file__).resolve().parents[1]


def make_runs(out: Path, experiments: int, controllers: tuple[str, ...]) -> int:
    """Write experiments x controllers run folders of one 50 s lap (10,000 rows) each."""
    base = load_experiment(ROOT / "configs" / "eight.yaml")
    rows = 0
    for name in controllers:
        result = simulate(base.for_controller(name))
        for i in range(experiments):
            run = result.experiment.model_copy(update={"name": f"eight{i + 1}"})
            summary = summary_document(run, result.summary(), result.status)
            write_run(run_dir(out, run, name), run, result.columns, result.data, summary)
            rows += len(result.data)
    return rows


def time_report(folder: Path, repeats: int = 5) -> tuple[list[float], float]:
    """Wall time of each report, and the least CPU time (all processes) one took."""
    walls, cpus = [], []
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        r = subprocess.run(
            [sys.executable, "-m", "afvsc_cli", "report", str(folder), "--out", str(folder / "r"),
             "--force"],
            capture_output=True, text=True, check=False,
        )  # fmt: skip
        walls.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
        if r.returncode != 0:
            sys.exit(f"report failed: {r.stderr}")
    return walls, min(cpus)


def main() -> None:
    print(
        f"{'layout':<30}{'runs':>5}{'rows':>8}{'figures':>9}{'CPU s':>7}{'best s':>8}   every run, s"
    )
    for label, experiments, controllers in (
        ("5 experiments x (vsc, afvsc)", 5, ("vsc", "afvsc")),
        ("10 experiments x afvsc", 10, ("afvsc",)),
    ):
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            rows = make_runs(folder, experiments, controllers)
            walls, cpu = time_report(folder)
            figures = len(list((folder / "r").rglob("*.png")))
            runs = experiments * len(controllers)
            every = " ".join(f"{w:.2f}" for w in walls)
            print(
                f"{label:<30}{runs:>5}{rows:>8}{figures:>9}{cpu:>7.1f}{min(walls):>8.2f}   {every}"
            )


if __name__ == "__main__":
    main()
