"""The model beside the robot: simulated runs and robot runs of one experiment, paired by
experiment name and controller, compared as distributions. Pure (no files, no drawing).

A robot run is one whose summary.json says plant `robot` (`afvsc run-robot`); the model's
side is every simulated run folder of the same experiment and controller (the realistic
scenario's where there are any, else all) and every seeds-only sweep of that experiment
(`afvsc sweep --seeds N` without a grid: one sample of the model per seed).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .runs import Run
from .tables import KIND_ORDER, Table, _f, _raw

METRICS = (("rms_xy_e", "RMS xy_e [m]"), ("rms_theta_e", "RMS theta_e [rad]"))
BAND = (10.0, 90.0)  # percentiles of the ranges drawn and tabled
LINES_UP_TO = 3  # runs drawn as separate lines; more as a median and a 10-90% band
GRID_DT = 0.1  # s, the common time grid of the bands (the robot's cycle)


LENGTH_RTOL, LENGTH_ATOL = 0.02, 0.25  # runs of one length: 50 s simulated, 49.9 s on a robot


def same_length(a: float, b: float) -> bool:
    """Run lengths close enough for their RMS to be compared (a robot run logs one row per
    SIP, so it can be a cycle or two short of the simulated length)."""
    return abs(a - b) <= max(LENGTH_ATOL, LENGTH_RTOL * max(abs(a), abs(b)))


@dataclass(frozen=True)
class SweepSample:
    """The runs of one controller in a seeds-only sweep: one sample of the model per seed."""

    folder: str  # relative to the results folder
    experiment: str
    controller: str
    rows: tuple[dict[str, float], ...]  # completed runs: duration and each metric
    failed: tuple[float, ...] = ()  # the durations of the runs that did not complete

    def values(self, metric: str) -> list[float]:
        return [r[metric] for r in self.rows if math.isfinite(r.get(metric, math.nan))]

    def of_length(self, duration: float) -> SweepSample:
        """Only the runs of this length."""
        rows = tuple(r for r in self.rows if same_length(r["duration"], duration))
        failed = tuple(d for d in self.failed if same_length(d, duration))
        return SweepSample(self.folder, self.experiment, self.controller, rows, failed)


@dataclass
class Side:
    """One side of a comparison: run folders (with time series) and sweep samples."""

    runs: list[Run] = field(default_factory=list)
    sweeps: list[SweepSample] = field(default_factory=list)

    def values(self, metric: str) -> list[float]:
        """Every completed run's value: the run folders', then the sweeps'."""
        out = [getattr(r, metric) for r in self.runs if r.status == "completed"]
        for s in self.sweeps:
            out += s.values(metric)
        return [v for v in out if math.isfinite(v)]

    @property
    def not_completed(self) -> int:
        runs = sum(r.status != "completed" for r in self.runs)
        return runs + sum(len(s.failed) for s in self.sweeps)

    def describe(self) -> str:
        """Where the values come from, e.g. `2 runs (realistic), sweep eight/sweep/seeds (200)`."""
        parts = []
        if self.runs:
            scenarios = ", ".join(sorted({r.scenario for r in self.runs}))
            parts.append(f"{len(self.runs)} run(s) ({scenarios})")
        parts += [f"sweep {s.folder} ({len(s.rows)})" for s in self.sweeps]
        return ", ".join(parts) or "none"


@dataclass
class Comparison:
    """The model's and the robot's runs of one experiment and controller."""

    experiment: str
    controller: str
    kind: str
    duration: float  # s, the length of the runs compared
    model: Side
    robot: Side


@dataclass(frozen=True)
class Distribution:
    n: int
    median: float
    low: float  # BAND[0] percentile
    high: float  # BAND[1] percentile


def distribution(values: Sequence[float]) -> Distribution | None:
    """Median and 10-90% range (numpy's linear percentiles); None without values."""
    if not values:
        return None
    a = np.asarray(values, dtype=float)
    lo, med, hi = np.percentile(a, [BAND[0], 50.0, BAND[1]])
    return Distribution(len(a), float(med), float(lo), float(hi))


def pair_runs(runs: Sequence[Run], sweeps: Sequence[SweepSample] = ()) -> list[Comparison]:
    """One comparison per experiment, controller and run length that has completed robot
    runs and model runs: RMS over runs of different lengths is not compared. Dry runs
    (the robot did not move) are left out; robot runs that did not complete are counted
    with the longest comparison of their experiment and controller."""
    out = []
    moved = [r for r in runs if r.robot and not r.summary.get("dry_run")]
    for key in dict.fromkeys((r.experiment, r.controller) for r in moved):
        robot = [r for r in moved if (r.experiment, r.controller) == key]
        simulated = [r for r in runs if not r.robot and (r.experiment, r.controller) == key]
        realistic = [r for r in simulated if r.scenario == "realistic"]
        samples = [s for s in sweeps if (s.experiment, s.controller) == key]
        completed = [r for r in robot if r.status == "completed"]
        lengths: list[float] = []
        for d in sorted((r.duration for r in completed), reverse=True):
            if not lengths or not same_length(d, lengths[-1]):
                lengths.append(d)
        for i, d in enumerate(lengths):
            here = [r for r in completed if same_length(r.duration, d)]
            if i == 0:
                here += [r for r in robot if r.status != "completed"]
            model = Side(
                [r for r in realistic or simulated if same_length(r.duration, d)],
                [m for m in (s.of_length(d) for s in samples) if m.rows or m.failed],
            )
            if model.runs or model.sweeps:
                out.append(Comparison(*key, robot[0].kind, d, model, Side(here)))

    def order(c: Comparison) -> tuple[str, int, str, float]:
        k = KIND_ORDER.index(c.kind) if c.kind in KIND_ORDER else len(KIND_ORDER)
        return (c.experiment, k, c.controller, -c.duration)

    return sorted(out, key=order)


def _median(d: Distribution | None) -> float | None:
    return d.median if d else None


def inside(values: Sequence[float], d: Distribution | None) -> int | None:
    """How many of values lie within the distribution's 10-90% range."""
    if d is None or d.n < 2:
        return None
    return sum(d.low <= v <= d.high for v in values)


def comparison_table(experiment: str, comparisons: Sequence[Comparison]) -> Table:
    """Per controller and metric: the model's prediction and the robot's measurement, each a
    median with its 10-90% range where there are several runs, and their ratio."""
    cells: list[tuple[str, ...]] = []
    raw: list[tuple[str, ...]] = []
    for c in comparisons:
        for metric, _ in METRICS:
            m, r = distribution(c.model.values(metric)), distribution(c.robot.values(metric))
            ratio = r.median / m.median if m and r and m.median > 0 else None
            k = inside(c.robot.values(metric), m)

            def rng(d: Distribution | None) -> str:
                return f"{d.low:.4f}-{d.high:.4f}" if d and d.n > 1 else "-"

            hit = f"{k} of {r.n}" if k is not None and r else "-"
            name = metric.removeprefix("rms_")
            cells.append((
                c.controller, c.kind, _f(c.duration, ".1f"), name, str(m.n if m else 0), _f(_median(m), ".4f"),
                rng(m), str(r.n if r else 0), _f(_median(r), ".4f"), rng(r),
                _f(ratio, ".2f"), hit,
            ))  # fmt: skip
            raw.append((
                c.controller, c.kind, _raw(c.duration), metric, str(m.n if m else 0), _raw(_median(m)),
                _raw(m.low if m else None), _raw(m.high if m else None), str(c.model.not_completed),
                str(r.n if r else 0), _raw(_median(r)), _raw(r.low if r else None),
                _raw(r.high if r else None), str(c.robot.not_completed), _raw(ratio),
                "" if k is None else str(k), c.model.describe(), c.robot.describe(),
            ))  # fmt: skip
    return Table(
        title=f"{experiment}: the model beside the robot",
        headers=(
            "controller", "kind", "length [s]", "RMS of", "model n", "predicted", "model 10-90%", "robot n",
            "measured", "robot 10-90%", "ratio", "robot in model range",
        ),
        csv_headers=(
            "controller", "kind", "duration_s", "metric", "model_n", "model_median", "model_p10",
            "model_p90", "model_not_completed", "robot_n", "robot_median", "robot_p10",
            "robot_p90", "robot_not_completed", "ratio_robot_model", "robot_in_model_p10_p90",
            "model_sources", "robot_sources",
        ),
        cells=cells,
        raw=raw,
        caption=(
            "Predicted: the median RMS of the simulated runs of the experiment (realistic "
            "scenario where there are any) and of its seeds-only sweeps; measured: the median "
            "RMS of its `afvsc run-robot` runs of the same length (within 2%); 10-90% ranges "
            "where there are several; m, rad. "
            "ratio = measured / predicted; the last column counts the robot runs inside the "
            "model's 10-90% range."
        ),
    )  # fmt: skip


# --- time series on a common grid, in the reference's frame -------------------------------


def time_grid(runs: Sequence[Run]) -> np.ndarray:
    """0, GRID_DT, ... up to the longest run."""
    end = max(float(r.column("t")[-1]) for r in runs)
    return np.arange(0.0, end + 1e-9, GRID_DT)


def on_grid(run: Run, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """values interpolated onto the grid; NaN outside the run's time span."""
    t = run.column("t")
    out = np.interp(grid, t, values)
    out[(grid < t[0]) | (grid > t[-1])] = np.nan
    return out


def band(series: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Median and the 10-90% range at each grid point, over the runs that cover it."""
    stack = np.vstack(series)
    with warnings.catch_warnings():  # a time no run covers stays NaN (a gap in the band)
        warnings.simplefilter("ignore", RuntimeWarning)
        lo, med, hi = np.nanpercentile(stack, [BAND[0], 50.0, BAND[1]], axis=0)
    return med, lo, hi


def in_frame(run: Run, anchor: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """The run's path moved rigidly so its reference pose at t = 0 is `anchor`: a robot
    run's reference is placed where its odometry starts, a simulation's where (41) says."""
    x0, y0, th0 = (float(run.column(c)[0]) for c in ("x_r", "y_r", "theta_r"))
    ax, ay, ath = anchor
    phi = ath - th0
    c, s = math.cos(phi), math.sin(phi)
    dx, dy = run.column("x") - x0, run.column("y") - y0
    return ax + c * dx - s * dy, ay + s * dx + c * dy


def anchor_of(run: Run) -> tuple[float, float, float]:
    return tuple(float(run.column(c)[0]) for c in ("x_r", "y_r", "theta_r"))  # type: ignore[return-value]
