"""Memory budgets, checked before anything runs: a run that would not fit is refused with
the field to change and the limit, instead of failing (or swapping) hours later.

`simulate` keeps every row of a run in memory until it writes the CSV: about 48 bytes per
value (a float object, its slot in the row tuple, its copy in the final array) plus about
300 bytes per row for the reference, and, when something acts at every integration step
(torque disturbances, velocity noise, heading drift), about 320 bytes per integration
step. These figures are measured with tracemalloc on the shipped configurations (a 50 s
ideal AFVSC run: 1.8 KB per row) and rounded up.
"""

from __future__ import annotations

import math

from ..config import Experiment
from ..control.registry import build_controller
from ..errors import ConfigError
from ..model.plant import Dynamic
from .rows import COLUMNS, REALISTIC_COLUMNS

RUN_BUDGET = 2_000_000_000  # bytes one run may hold
SERIES_CHUNK_BUDGET = 250_000_000  # bytes of kept series per batch chunk (--keep-runs)
MAX_STUDY_RUNS = 200_000  # runs of one sweep or tune: each keeps its experiment and metrics
BYTES_PER_VALUE = 48
BYTES_PER_ROW = 300
BYTES_PER_STEP_DISTURBANCE = 320
# the columns every run has, plus at most the plant's (the dynamic one's torques) and the
# realistic scenario's; the controller's own are counted from the controller
BASE_COLUMNS = len(COLUMNS) + len(Dynamic.extra_columns) + len(REALISTIC_COLUMNS)


def step_disturbances_active(e: Experiment) -> bool:
    """Whether something acts at every integration step (model/disturbances.py)."""
    d = e.disturbances
    drift = e.scenario == "realistic" and e.realistic.firmware.odometry.heading_random_walk
    return bool(d.torque.active or any(d.velocity_noise) or drift)


def run_columns(experiment: Experiment) -> int:
    """An upper bound on the number of columns of the experiment's first controller."""
    c = experiment.controllers[0]
    return BASE_COLUMNS + len(build_controller(c, experiment.command_limits).extra_columns)


def run_bytes(experiment: Experiment) -> int:
    """Memory `simulate` needs for the experiment's first controller, bytes (estimate)."""
    rows = experiment.control_steps
    per_row = BYTES_PER_VALUE * run_columns(experiment) + BYTES_PER_ROW
    steps = experiment.sampling.steps if step_disturbances_active(experiment) else 0
    return rows * per_row + steps * BYTES_PER_STEP_DISTURBANCE


def series_bytes(experiment: Experiment) -> int:
    """Bytes of one run's kept time series in the batch engine (float64 per value)."""
    return 8 * experiment.control_steps * run_columns(experiment)


def _size(n: float) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def duration_field(option: float | None) -> str:
    """What sets the run length: the --duration option if given, else the file's field."""
    return "--duration" if option is not None else "sampling.duration"


def check_run(
    experiment: Experiment, field: str = "sampling.duration", budget: int = RUN_BUDGET
) -> None:
    """ConfigError naming `field` when one run would need more than `budget` bytes."""
    need = run_bytes(experiment)
    if need <= budget:
        return
    s = experiment.sampling
    longest = s.duration * budget / need
    raise ConfigError(
        f"{field}: a {s.duration:g} s run is {experiment.control_steps:.3g} rows "
        f"({experiment.sampling.steps:.3g} steps of {s.dt:g} s), about {_size(need)} in memory; "
        f"the limit is {_size(budget)} a run (here about {math.floor(longest):g} s at most)"
    )


def check_study(
    experiments: list[Experiment] | tuple[Experiment, ...],
    field: str = "--duration",
    workers: int = 1,
    budget: int = RUN_BUDGET,
) -> None:
    """Each run within the budget, with `workers` runs in memory at a time."""
    seen: set[tuple[object, ...]] = set()
    for e in experiments:
        s = e.sampling
        key = (s.duration, s.dt, e.control_period, e.controllers[0].kind, e.scenario,
               step_disturbances_active(e))  # fmt: skip
        if key not in seen:
            seen.add(key)
            check_run(e, field, budget // max(1, workers))


def check_study_size(runs: int, what: str) -> None:
    """ConfigError when a study would hold more than MAX_STUDY_RUNS runs."""
    if runs > MAX_STUDY_RUNS:
        raise ConfigError(
            f"{what}: {runs:,} runs; the limit is {MAX_STUDY_RUNS:,} runs a study "
            "(fewer grid points, seeds or controllers)"
        )


# run-robot keeps, per SIP, the six series of its summary and the period and latency:
# eight list entries of a float object and its slot; SIPs come at most every 50 ms
ROBOT_BYTES_PER_ROW = 300
FASTEST_SIP_CYCLE = 0.05  # s


def check_robot_run(experiment: Experiment, field: str, budget: int = RUN_BUDGET) -> None:
    """ConfigError naming `field` when a robot run of this length would not fit."""
    rows = experiment.sampling.duration / FASTEST_SIP_CYCLE
    need = rows * ROBOT_BYTES_PER_ROW
    if need > budget:
        longest = budget / ROBOT_BYTES_PER_ROW * FASTEST_SIP_CYCLE
        raise ConfigError(
            f"{field}: a {experiment.sampling.duration:g} s robot run is up to {rows:.3g} SIPs, "
            f"about {_size(need)} in memory; the limit is {_size(budget)} a run "
            f"(about {math.floor(longest):g} s at most)"
        )


def series_chunk_size(experiment: Experiment, budget: int = SERIES_CHUNK_BUDGET) -> int:
    """Runs per batch chunk when their series are kept: as many as `budget` holds, >= 1."""
    return max(1, budget // max(1, series_bytes(experiment)))


def check_duration(experiment: Experiment, duration: float | None, robot: bool = False) -> None:
    """A --duration within the memory budget, checked before any run is built from it (a
    length beyond the budget is told as such, not as a count of dt steps)."""
    if duration is None or not math.isfinite(duration) or not duration > 0:
        return  # no option, or one that for_controller refuses for what it is
    sampling = experiment.sampling.model_copy(update={"duration": duration})
    trial = experiment.model_copy(update={"sampling": sampling})
    if robot:
        check_robot_run(trial, "--duration")
    else:
        check_run(trial, "--duration")
