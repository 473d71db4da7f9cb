"""The single-run simulator: a fixed-step forward-Euler loop returning a SimulationResult.

Step order: at step k everything is evaluated at t_k from the state at t_k; row k holds that
state, its errors and the control applied over [t_k, t_k+1); then the adaptive parameters
and the plant advance by forward Euler to t_k+1.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .config import Experiment
from .controllers import build_controller
from .errors import SimulationError
from .metrics import rms, total_variation_rate
from .plant import build_plant
from .posture import pose_from_error, posture_error
from .trajectory import reference

COLUMNS: tuple[str, ...] = (
    "t", "x", "y", "theta", "x_r", "y_r", "theta_r", "v_r", "omega_r",
    "x_e", "y_e", "theta_e", "xy_e", "v_c", "omega_c", "v", "omega", "v_e", "omega_e",
    "sigma1", "sigma2", "sigma1_star", "sigma2_star", "comp1", "comp2",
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
        duration = self.experiment.sampling.dt * len(self.data)
        v_c, w_c = self.column("v_c"), self.column("omega_c")
        out: dict[str, Any] = {
            "rms_xy_e": rms(self.column("xy_e")),
            "rms_theta_e": rms(self.column("theta_e")),
            "chattering_v_c": total_variation_rate(v_c, duration),
            "chattering_omega_c": total_variation_rate(w_c, duration),
            "max_abs_v_c": float(np.max(np.abs(v_c))),
            "max_abs_omega_c": float(np.max(np.abs(w_c))),
            "steps": len(self.data),
            "dt": self.experiment.sampling.dt,
            "duration": duration,
            "wall_time_s": self.wall_time,
        }
        out.update(self.extra_summary)
        return out


def simulate(experiment: Experiment) -> SimulationResult:
    """Run the experiment's first (usually only) controller over its sampling grid."""
    started = time.perf_counter()
    cfg = experiment.controllers[0]
    ctrl = build_controller(cfg)
    plant = build_plant(experiment.plant, experiment.robot)
    dt, n = experiment.sampling.dt, experiment.sampling.steps
    t = np.arange(n) * dt
    ref = reference(experiment.trajectory, t)
    ts, xr, yr, thr, vr, wr = (a.tolist() for a in (t, ref.x, ref.y, ref.theta, ref.v, ref.omega))
    x0, y0, th0 = pose_from_error(xr[0], yr[0], thr[0], *experiment.trajectory.initial_error)
    ps = plant.initial_state(x0, y0, th0)
    cs: Any = ctrl.initial_state()
    rows: list[tuple[float, ...]] = []
    append, isfinite, hypot = rows.append, math.isfinite, math.hypot
    ctrl_step, plant_step = ctrl.step, plant.step
    for k in range(n):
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
    data = np.array(rows, dtype=float)
    if not np.all(np.isfinite(data)):
        k = int(np.argmax(~np.all(np.isfinite(data), axis=1)))
        raise SimulationError(f"t={ts[k]:.4f} s: a logged value is not finite")
    columns = COLUMNS + ctrl.extra_columns + plant.extra_columns
    return SimulationResult(experiment, columns, data, time.perf_counter() - started)


def _where(t: float, ps: Any) -> str:
    return f"t={t:.4f} s, pose=({ps.x:.6g}, {ps.y:.6g}, {ps.theta:.6g})"
