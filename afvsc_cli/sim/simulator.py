"""The single-run simulator: a fixed-step forward-Euler loop returning a SimulationResult.

Step order: at control instant t_j = j control_period everything is evaluated from the
state at t_j; the controller's command is held over [t_j, t_j+1) (zero-order hold) after
`command_delay` periods in flight; the plant advances by forward Euler at dt underneath.
Row j holds the state at t_j, its errors, the command computed there and the velocities
executed over the first integration step; then the adaptive parameters advance to t_j+1.
With control_period = dt and no delay this is the ideal scenario's original loop.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import Experiment
from ..control.registry import build_controller
from ..errors import SimulationError
from ..model.command_link import CommandLink
from ..model.command_timing import draw_timing
from ..model.disturbances import step_disturbances
from ..model.firmware import SimulatedFirmware
from ..model.plant import PlantOutput, StepDisturbance, build_plant
from ..model.posture import pose_from_error, posture_error
from ..model.trajectory import reference
from .budget import check_run
from .summary import run_summary

COLUMNS: tuple[str, ...] = (
    "t", "x", "y", "theta", "x_r", "y_r", "theta_r", "v_r", "omega_r",
    "x_e", "y_e", "theta_e", "xy_e", "v_c", "omega_c", "v", "omega", "v_e", "omega_e",
    "sigma1", "sigma2", "sigma1_star", "sigma2_star", "comp1", "comp2",
)  # fmt: skip
# The realistic scenario logs what the controller sees (odometry) in the columns above and
# appends the true pose, the true errors and the commands as sent (VEL mm/s, RVEL deg/s).
REALISTIC_COLUMNS: tuple[str, ...] = (
    "x_true", "y_true", "theta_true", "x_e_true", "y_e_true", "theta_e_true", "xy_e_true",
    "vel_cmd", "rvel_cmd",
)  # fmt: skip


@dataclass
class SimulationResult:
    """Time series of one run (rows x columns) and what produced it."""

    experiment: Experiment
    columns: tuple[str, ...]
    data: np.ndarray
    wall_time: float
    status: str = "completed"
    extra_summary: dict[str, Any] = field(default_factory=dict)

    @property
    def controller(self) -> Any:
        return self.experiment.controllers[0]

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def summary(self) -> dict[str, Any]:
        out = run_summary(self.experiment, self.columns, self.data, self.wall_time)
        out.update(self.extra_summary)
        return out


@dataclass
class _Run:
    """What every loop needs: the grid, the reference as floats, the controller."""

    experiment: Experiment
    period: float
    n_sub: int
    t: list[float]
    xr: list[float]
    yr: list[float]
    thr: list[float]
    vr: list[float]
    wr: list[float]
    start: tuple[float, float, float]
    disturbance: list[StepDisturbance] | None


def simulate(
    experiment: Experiment, progress: Callable[[int], None] | None = None
) -> SimulationResult:
    """Run the experiment's first (usually only) controller over its sampling grid; a run
    that would not fit in memory is refused first (sim/budget.py). `progress(rows)` is told
    of every PROGRESS_EVERY rows computed (for a display)."""
    check_run(experiment)
    try:
        with np.errstate(all="ignore"):  # non-finite values are caught below, with where
            return _simulate(experiment, general=False, progress=progress)
    except (ArithmeticError, ValueError) as exc:  # e.g. math.floor(nan), float overflow
        raise SimulationError(
            f"the run failed numerically ({type(exc).__name__}: {exc}): are the configured "
            "values physically sensible?"
        ) from None


PROGRESS_EVERY = 500


class _Reporting:
    """A controller that counts its steps for a progress display, else the same controller."""

    def __init__(self, ctrl: Any, progress: Callable[[int], None]) -> None:
        self._ctrl, self._progress, self._steps = ctrl, progress, 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._ctrl, name)

    def step(self, *args: Any) -> Any:
        self._steps += 1
        if self._steps % PROGRESS_EVERY == 0:
            self._progress(PROGRESS_EVERY)
        return self._ctrl.step(*args)


def _simulate(
    experiment: Experiment, general: bool, progress: Callable[[int], None] | None = None
) -> SimulationResult:
    """`general` forces the general loop even where the ideal scenario's fast one applies."""
    started = time.perf_counter()
    ctrl: Any = build_controller(experiment.controllers[0], experiment.command_limits)
    if progress is not None:
        ctrl = _Reporting(ctrl, progress)
    dt, n_sub, n = experiment.sampling.dt, experiment.substeps, experiment.control_steps
    realistic = experiment.scenario == "realistic"
    t = np.arange(n) * (n_sub * dt)
    ref = reference(experiment.trajectory, t)
    ts, xr, yr, thr, vr, wr = (a.tolist() for a in (t, ref.x, ref.y, ref.theta, ref.v, ref.omega))
    odometry = experiment.realistic.firmware.odometry if realistic else None
    steps, step_dt = n_sub, dt
    if realistic:  # the kinematic drive takes one step per packet cycle
        fw = SimulatedFirmware(experiment.robot, experiment.applied_firmware)
        steps, step_dt = fw.steps_per_cycle(n_sub, dt, experiment.control_period)
    run = _Run(
        experiment,
        dt if n_sub == 1 else experiment.control_period,
        n_sub,
        ts, xr, yr, thr, vr, wr,
        pose_from_error(xr[0], yr[0], thr[0], *experiment.trajectory.initial_error),
        step_disturbances(experiment.disturbances, n * steps, step_dt, odometry),
    )  # fmt: skip
    timing: dict[str, Any] = {}
    if realistic:
        rows, timing = _run_realistic(run, ctrl)
        extra = REALISTIC_COLUMNS
    else:
        fast = n_sub == 1 and experiment.command_delay == 0 and run.disturbance is None
        rows, extra = (
            (_run_ideal_fast(run, ctrl) if fast and not general else _run_ideal(run, ctrl)),
            (),
        )
    data = np.array(rows, dtype=float)
    if not np.all(np.isfinite(data)):
        k = int(np.argmax(~np.all(np.isfinite(data), axis=1)))
        raise SimulationError(f"t={ts[k]:.4f} s: a logged value is not finite")
    plant_cols = realistic_plant_columns(experiment) if realistic else _plant_columns(experiment)
    columns = COLUMNS + ctrl.extra_columns + plant_cols + extra
    return SimulationResult(
        experiment, columns, data, time.perf_counter() - started, extra_summary=timing
    )


def _plant_columns(experiment: Experiment) -> tuple[str, ...]:
    return build_plant(experiment.plant, experiment.robot).extra_columns


def realistic_plant_columns(experiment: Experiment) -> tuple[str, ...]:
    """The drive's own columns: wheel torques on the dynamic drive, none on the kinematic."""
    return SimulatedFirmware(experiment.robot, experiment.realistic.firmware).loop.extra_columns


def _run_ideal_fast(run: _Run, ctrl: Any) -> list[tuple[float, ...]]:
    """The ideal scenario at control_period = dt, no delay, no per-step disturbance."""
    e = run.experiment
    plant = build_plant(e.plant, e.robot, e.disturbances)
    dt, ts, xr, yr, thr, vr, wr = e.sampling.dt, run.t, run.xr, run.yr, run.thr, run.vr, run.wr
    ps = plant.initial_state(*run.start)
    cs: Any = ctrl.initial_state()
    rows: list[tuple[float, ...]] = []
    append, isfinite, hypot = rows.append, math.isfinite, math.hypot
    ctrl_step, plant_step = ctrl.step, plant.step
    for k in range(len(ts)):
        x, y, th = ps.x, ps.y, ps.theta
        if not isfinite(x + y + th + ps.v + ps.omega):
            raise SimulationError(_where(ts[k], ps) + ": the state is not finite")
        xe, ye, te = posture_error(x, y, th, xr[k], yr[k], thr[k])  # (7)
        try:
            cmd, cs = ctrl_step(cs, xe, ye, te, vr[k], wr[k], dt)
        except SimulationError as exc:
            raise SimulationError(f"{_where(ts[k], ps)}, x_e={xe:.6g}: {exc}") from None
        out, ps = plant_step(ps, cmd.v_c, cmd.omega_c, dt)
        append((
            ts[k], x, y, th, xr[k], yr[k], thr[k], vr[k], wr[k], xe, ye, te, hypot(xe, ye),
            cmd.v_c, cmd.omega_c, out.v, out.omega, cmd.v_c - out.v, cmd.omega_c - out.omega,
            cmd.sigma1, cmd.sigma2, cmd.sigma1_star, cmd.sigma2_star, cmd.comp1, cmd.comp2,
            *cmd.extra, *out.extra,
        ))  # fmt: skip
    return rows


def _run_ideal(run: _Run, ctrl: Any) -> list[tuple[float, ...]]:
    """The ideal scenario with any control period, command delay and disturbances."""
    e = run.experiment
    plant = build_plant(e.plant, e.robot, e.disturbances)
    dt, n_sub, dist = e.sampling.dt, run.n_sub, run.disturbance
    ps = plant.initial_state(*run.start)
    cs: Any = ctrl.initial_state()
    pending: deque[tuple[float, float]] = deque([(0.0, 0.0)] * e.command_delay)
    rows: list[tuple[float, ...]] = []
    for j in range(len(run.t)):
        x, y, th = ps.x, ps.y, ps.theta
        if not math.isfinite(x + y + th + ps.v + ps.omega):
            raise SimulationError(_where(run.t[j], ps) + ": the state is not finite")
        xe, ye, te, cmd, cs = _control(run, ctrl, cs, j, x, y, th, ps)
        va, wa = cmd.v_c, cmd.omega_c
        if pending:  # the robot starts at rest and executes zero until the first arrives
            pending.append((va, wa))
            va, wa = pending.popleft()
        k0 = j * n_sub
        if dist is None:
            out, ps = plant.step(ps, va, wa, dt)
            for _ in range(n_sub - 1):
                _, ps = plant.step(ps, va, wa, dt)
        else:
            out, ps = plant.step(ps, va, wa, dt, disturbance=dist[k0])
            for k in range(k0 + 1, k0 + n_sub):
                _, ps = plant.step(ps, va, wa, dt, disturbance=dist[k])
        rows.append(_row(run, j, x, y, th, xe, ye, te, cmd, out) + (*cmd.extra, *out.extra))
    return rows


def _run_realistic(run: _Run, ctrl: Any) -> tuple[list[tuple[float, ...]], dict[str, Any]]:
    """Controller on odometry -> VEL/RVEL in protocol units -> the run's timing (delay,
    phase, late cycles) -> firmware (per cycle on the kinematic drive, at dt on the dynamic).

    Row j holds the state at t_j as the SIP of t_j reports it (odometric pose, the wheels'
    velocities), the command computed there and, in `vel_cmd, rvel_cmd`, the command in
    force over [t_j, t_j+1) after the cycle's switch. Also returns the drawn timing (the
    phase at the start, the share of late cycles) for summary.json."""
    e = run.experiment
    fw = SimulatedFirmware(e.robot, e.applied_firmware, e.disturbances)
    loop, link = fw.loop, CommandLink.from_experiment(e)
    steps, step_dt = fw.steps_per_cycle(run.n_sub, e.sampling.dt, e.control_period)
    timing = draw_timing(
        e.realistic.firmware.timing, e.disturbances.seed, len(run.t), steps, e.command_delay
    )
    dist, delay = run.disturbance, e.command_delay
    odometric = e.realistic.feedback == "odometry"
    fs = fw.initial_state(*run.start)
    cs: Any = ctrl.initial_state()
    sent: list[tuple[float, float]] = []
    in_force: tuple[float, float] = (0.0, 0.0)  # (VEL, RVEL); the robot starts at rest
    rows: list[tuple[float, ...]] = []
    for j in range(len(run.t)):
        p = fs.plant
        xt, yt, tht = p.x, p.y, p.theta
        if not math.isfinite(xt + yt + tht + p.v + p.omega):
            raise SimulationError(_where(run.t[j], p) + ": the state is not finite")
        x, y, th = fw.odometry_pose(fs) if odometric else (xt, yt, tht)
        reported = PlantOutput(*fw.reported_velocities(fs))
        xe, ye, te, cmd, cs = _control(run, ctrl, cs, j, x, y, th, p)
        sent.append(link.to_wire(cmd.v_c, cmd.omega_c))
        k = timing.command_index(j, delay)
        new = sent[k] if k >= 0 else in_force
        switch = int(timing.switch[j])
        k0, extra = j * steps, ()
        for i in range(steps):
            va, wa = link.to_si(*(in_force if i < switch else new))
            d = None if dist is None else dist[k0 + i]
            out, fs = fw.step(fs, va, wa, step_dt, loop, disturbance=d)
            if i == 0:
                extra = out.extra
        in_force = new
        xet, yet, tet = posture_error(xt, yt, tht, run.xr[j], run.yr[j], run.thr[j])
        rows.append(
            _row(run, j, x, y, th, xe, ye, te, cmd, reported)
            + (*cmd.extra, *extra, xt, yt, tht, xet, yet, tet, math.hypot(xet, yet), *new)
        )
    drawn = {
        "timing_phase_start": float(timing.phase[0]),
        "timing_late_share": float(timing.late.mean()),
    }
    return rows, drawn


def _control(
    run: _Run, ctrl: Any, cs: Any, j: int, x: float, y: float, th: float, ps: Any
) -> tuple[float, float, float, Any, Any]:
    """Errors (7) of the measured pose and the controller's command at t_j."""
    xe, ye, te = posture_error(x, y, th, run.xr[j], run.yr[j], run.thr[j])
    try:
        cmd, cs = ctrl.step(cs, xe, ye, te, run.vr[j], run.wr[j], run.period)
    except SimulationError as exc:
        raise SimulationError(f"{_where(run.t[j], ps)}, x_e={xe:.6g}: {exc}") from None
    return xe, ye, te, cmd, cs


def _row(
    run: _Run, j: int, x: float, y: float, th: float, xe: float, ye: float, te: float,
    cmd: Any, out: Any,
) -> tuple[float, ...]:  # fmt: skip
    """The required columns (COLUMNS) of row j."""
    return (
        run.t[j], x, y, th, run.xr[j], run.yr[j], run.thr[j], run.vr[j], run.wr[j],
        xe, ye, te, math.hypot(xe, ye), cmd.v_c, cmd.omega_c, out.v, out.omega,
        cmd.v_c - out.v, cmd.omega_c - out.omega,
        cmd.sigma1, cmd.sigma2, cmd.sigma1_star, cmd.sigma2_star, cmd.comp1, cmd.comp2,
    )  # fmt: skip


def _where(t: float, ps: Any) -> str:
    return f"t={t:.4f} s, pose=({ps.x:.6g}, {ps.y:.6g}, {ps.theta:.6g})"
