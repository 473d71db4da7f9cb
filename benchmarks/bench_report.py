"""Speed of `afvsc report`: 10 runs of 10,000 rows each (target <= 15 s).

Run: python benchmarks/bench_report.py. Simulates the runs once into a temporary folder
(not timed), then times `afvsc report` on them as a user runs it (a fresh process, PNG
figures) in two layouts: 5 experiments x 2 controllers (5 groups, 25 figures) and
10 experiments x 1 controller (10 groups, 50 figures: the worst case for 10 runs).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from afvsc_cli.config import load_experiment
from afvsc_cli.outputs import run_dir, summary_document, write_run
from afvsc_cli.simulator import simulate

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


def time_report(folder: Path, repeats: int = 5) -> list[float]:
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = subprocess.run(
            [sys.executable, "-m", "afvsc_cli", "report", str(folder), "--out", str(folder / "r")],
            capture_output=True, text=True, check=False,
        )  # fmt: skip
        walls.append(time.perf_counter() - t0)
        if r.returncode != 0:
            sys.exit(f"report failed: {r.stderr}")
    return walls


def main() -> None:
    print(f"{'layout':<30}{'runs':>5}{'rows':>8}{'figures':>9}{'best s':>8}   every run, s")
    for label, experiments, controllers in (
        ("5 experiments x (vsc, afvsc)", 5, ("vsc", "afvsc")),
        ("10 experiments x afvsc", 10, ("afvsc",)),
    ):
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            rows = make_runs(folder, experiments, controllers)
            walls = time_report(folder)
            figures = len(list((folder / "r").rglob("*.png")))
            runs = experiments * len(controllers)
            every = " ".join(f"{w:.2f}" for w in walls)
            print(f"{label:<30}{runs:>5}{rows:>8}{figures:>9}{min(walls):>8.2f}   {every}")


if __name__ == "__main__":
    main()
