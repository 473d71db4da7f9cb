"""The batch engine: N runs of one experiment advanced in lockstep on numpy arrays.

The runs share everything structural (trajectory, dt, run length, plant kind, controller
kind and breakpoints); the numbers listed in ARRAYABLE may differ per run. Each step calls
the same controller and plant code as the single-run simulator (`afvsc_cli/sim/simulator.py`),
with `ops=ARRAY` on arrays of shape (N,), in the same step order. Summaries are streamed;
the full time series is kept only when asked. A run that reaches the singular region of
(18) or a non-finite value is marked failed from that step on, never averaged.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from math import isfinite
from typing import Any

import numpy as np

from ..config import Experiment
from ..config.scenarios import Disturbances
from ..control.controllers import build_controller
from ..control.sliding_surfaces import SINGULAR_FRACTION, singular_margin
from ..errors import ConfigError, SimulationError
from ..model.plant import Dynamic, build_plant, dynamic_constants
from ..model.posture import pose_from_error, posture_error
from ..model.trajectory import reference
from ..ops import ARRAY
from .simulator import COLUMNS, SimulationResult

Path_ = tuple[str | int, ...]

# Numbers that may differ between the runs of one batch (paths into Experiment.as_dict()).
_ROBOT = "mass inertia wheel_radius half_wheel_separation com_offset max_wheel_torque"
ARRAYABLE: frozenset[Path_] = frozenset(
    [("trajectory", "initial_error", i) for i in range(3)]
    + [("robot", f) for f in f"{_ROBOT} max_linear_velocity max_angular_velocity".split()]
    + [("plant", f) for f in ("kp_v", "kp_omega", "kd_v", "kd_omega", "eta_v", "eta_omega")]
    + [("plant", "initial_velocity", i) for i in range(2)]
    + [("controllers", 0, "lambda", i) for i in range(3)]
    + [("controllers", 0, f, i) for f in ("k", "g") for i in range(2)]
    + [("controllers", 0, "adaptation_rate")]
)

# Every key the engine understands; anything else (a later feature) is not covered.
_KNOWN_KEYS: dict[str, frozenset[str]] = {
    where: frozenset(keys.split())
    for where, keys in {
        "": "name trajectory sampling robot plant scenario controllers run_robot robot_settings",  # robot only
        "trajectory": "kind initial_error x_amplitude y_amplitude period phase radius speed heading",
        "sampling": "dt duration",
        "robot": "model mass inertia wheel_radius half_wheel_separation com_offset "
        "max_wheel_torque max_linear_velocity max_angular_velocity",
        "plant": "kind pd_output saturate_torque kp_v kp_omega kd_v kd_omega eta_v eta_omega "
        "initial_velocity",
        "controllers[0]": "name kind lambda k g breakpoints adaptation_rate",
        "controllers[0].breakpoints": "sigma1 sigma2",
    }.items()
}
_KINDS = {"scenario": {"ideal"}, "plant": {"kinematic", "dynamic"}, "controller": {"vsc", "afvsc"}}

# Keys of later features the engine covers only at their defaults (their effect is then
# nil): the control period and command delay, the disturbances, AFVSC's windup remedies.
# `realistic` is inert in the ideal scenario, the only one covered.
_AT_DEFAULT: dict[str, dict[str, Any]] = {
    "": {"disturbances": Disturbances().model_dump(mode="json"), "realistic": None},
    "sampling": {"control_period": None, "command_delay": (None, 0)},
    "controllers[0]": {
        "leakage": [0.0, 0.0],
        "beta_max": None,
        "conditional_integration": False,
        "dead_zone": [0.0, 0.0],
        "command_limits": None,
    },
}

METRICS: tuple[str, ...] = (
    "rms_xy_e",
    "rms_theta_e",
    "chattering_v_c",
    "chattering_omega_c",
    "max_abs_v_c",
    "max_abs_omega_c",
)


def check_supported(experiment: Experiment) -> None:
    """Raise ConfigError naming what the batch engine does not cover (then use simulate())."""
    _check(experiment)


def batch_key(experiment: Experiment) -> str:
    """Equal for experiments that can share one batch: all but the ARRAYABLE numbers agree."""
    return _key(_without_defaults(experiment.as_dict()))


def supported_key(experiment: Experiment) -> str:
    """check_supported and batch_key at once (one dump of the experiment)."""
    return _key(_check(experiment))


def _check(experiment: Experiment) -> dict[str, Any]:
    if len(experiment.controllers) != 1:
        raise ConfigError("the batch engine runs one controller per run")
    data = experiment.as_dict()
    c = data["controllers"][0]
    kinds = (
        ("scenario", data["scenario"]),
        ("plant", data["plant"]["kind"]),
        ("controller", c["kind"]),
    )
    for what, value in kinds:
        if value not in _KINDS[what]:
            raise ConfigError(f"the batch engine does not cover {what} {value!r}")
    sections = {"": data, "controllers[0]": c, "controllers[0].breakpoints": c.get("breakpoints")}
    sections.update({k: data[k] for k in ("trajectory", "sampling", "robot", "plant")})
    dt = data["sampling"]["dt"]
    for where, section in sections.items():
        for key in section or {}:
            path = f"{where}.{key}" if where else key
            if key in _AT_DEFAULT.get(where, {}):
                if not _at_default(where, key, section[key], dt):
                    raise ConfigError(f"the batch engine does not cover {path} (only its default)")
            elif key not in _KNOWN_KEYS[where]:
                raise ConfigError(f"the batch engine does not cover {path}")
    return _without_defaults(data)


def _at_default(where: str, key: str, value: Any, dt: float) -> bool:
    default = _AT_DEFAULT[where][key]
    if where == "" and key == "realistic":
        return True
    if where == "" and key == "disturbances":  # the seed is inert with every source off
        return {**value, "seed": 0} == default
    if key == "control_period":
        return value is None or value == dt
    return value in default if isinstance(default, tuple) else value == default


def _without_defaults(data: dict[str, Any]) -> dict[str, Any]:
    """The dump without the at-default keys, so batch keys do not depend on them."""
    dt = data["sampling"]["dt"]

    def strip(where: str, section: dict[str, Any]) -> dict[str, Any]:
        known = _AT_DEFAULT[where]
        return {
            k: v for k, v in section.items() if not (k in known and _at_default(where, k, v, dt))
        }

    out = strip("", data)
    out["sampling"] = strip("sampling", data["sampling"])
    out["controllers"] = [strip("controllers[0]", c) for c in data["controllers"]]
    return out


def _key(data: dict[str, Any]) -> str:
    for path in ARRAYABLE:
        node: Any = data
        try:
            for key in path[:-1]:
                node = node[key]
            node[path[-1]] = None
        except (KeyError, IndexError, TypeError):
            continue  # a field of another kind (g of an AFVSC, kp_v of a kinematic plant)
    return json.dumps(data, sort_keys=True)


@dataclass
class BatchResult:
    """Per-run summaries (arrays of N) and, when kept, the series (steps x columns x N)."""

    experiments: list[Experiment]
    columns: tuple[str, ...]
    metrics: dict[str, np.ndarray]
    failed_step: np.ndarray  # -1 for a completed run
    messages: list[str]
    wall_time: float
    series: np.ndarray | None = None

    @property
    def failed(self) -> np.ndarray:
        return self.failed_step >= 0

    def summary(self, i: int) -> dict[str, Any]:
        """Run i's metrics with the keys of SimulationResult.summary() (NaN if it failed)."""
        s = self.experiments[i].sampling
        out: dict[str, Any] = {m: float(self.metrics[m][i]) for m in METRICS}
        out.update(steps=s.steps, dt=s.dt, duration=s.dt * s.steps)
        out["wall_time_s"] = self.wall_time / len(self.experiments)
        return out

    def result(self, i: int) -> SimulationResult:
        """Run i as the single-run simulator returns it; raises SimulationError if it failed."""
        if self.failed_step[i] >= 0:
            raise SimulationError(self.messages[i])
        if self.series is None:
            raise ValueError("the series were not kept (keep_series=False)")
        data = np.ascontiguousarray(self.series[:, :, i])
        return SimulationResult(
            self.experiments[i], self.columns, data, self.wall_time / len(self.experiments)
        )


def _stack(values: Sequence[float]) -> Any:
    """One float if every run has the same value, else an array of runs."""
    first = values[0]
    return first if all(v == first for v in values) else np.array(values, dtype=float)


def _controller(experiments: Sequence[Experiment]) -> Any:
    cfgs = [e.controllers[0] for e in experiments]
    ctrl = build_controller(cfgs[0])
    fields: dict[str, Any] = {
        "lam": tuple(_stack([c.lambda_[i] for c in cfgs]) for i in range(3)),
        "k": tuple(_stack([c.k[i] for c in cfgs]) for i in range(2)),  # type: ignore[union-attr]
    }
    if cfgs[0].kind == "vsc":
        fields["g"] = tuple(_stack([c.g[i] for c in cfgs]) for i in range(2))  # type: ignore[union-attr]
    else:
        fields["rate"] = _stack([c.adaptation_rate for c in cfgs])  # type: ignore[union-attr]
    return replace(ctrl, **fields)


def _plant(experiments: Sequence[Experiment]) -> Any:
    plant = build_plant(experiments[0].plant, experiments[0].robot)
    if isinstance(plant, Dynamic):
        per_run = [dynamic_constants(e.robot, e.plant) for e in experiments]  # type: ignore[arg-type]
        return replace(plant, constants=tuple(_stack(col) for col in zip(*per_run)))
    return plant


def simulate_batch(
    experiments: Sequence[Experiment],
    keep_series: bool = False,
    progress: Callable[[int], None] | None = None,
) -> BatchResult:
    """Simulate every experiment (one controller each, one batch_key) in lockstep.

    `progress(steps_done)` is called every few hundred steps.
    """
    started = time.perf_counter()
    exps = list(experiments)
    if not exps:
        raise ValueError("no experiments to simulate")
    keys = {supported_key(e) for e in {id(e): e for e in exps}.values()}
    if len(keys) > 1:
        raise ValueError("the experiments of one batch must share everything but ARRAYABLE")
    first = exps[0]
    ctrl, plant = _controller(exps), _plant(exps)
    dt, n, runs = first.sampling.dt, first.sampling.steps, len(exps)
    t = np.arange(n) * dt
    ref = reference(first.trajectory, t)
    ts, xr, yr, thr, vr, wr = (a.tolist() for a in (t, ref.x, ref.y, ref.theta, ref.v, ref.omega))
    err = np.array([e.trajectory.initial_error for e in exps], dtype=float).T
    ps = plant.initial_state(*pose_from_error(xr[0], yr[0], thr[0], err[0], err[1], err[2], ARRAY))
    cs: Any = ctrl.initial_state(ARRAY, np.zeros(runs))
    columns = COLUMNS + ctrl.extra_columns + plant.extra_columns
    series = np.empty((n, len(columns), runs)) if keep_series else None
    zero = np.zeros(runs)
    sq_xy, sq_th, tv_v, tv_w, mx_v, mx_w = (zero.copy() for _ in range(6))
    failed_step = np.full(runs, -1)
    messages = [""] * runs
    prev_v = prev_w = zero
    ctrl_step, plant_step, maximum, absolute = ctrl.step, plant.step, np.maximum, np.abs
    with np.errstate(all="ignore"):
        for k in range(n):
            x, y, th = ps.x, ps.y, ps.theta
            xe, ye, te = posture_error(x, y, th, xr[k], yr[k], thr[k], ARRAY)  # (7)
            cmd, cs = ctrl_step(cs, xe, ye, te, vr[k], wr[k], dt, ARRAY)
            out, nxt = plant_step(ps, cmd.v_c, cmd.omega_c, dt, ARRAY)
            v_c, w_c = cmd.v_c, cmd.omega_c
            # A non-finite pose makes v_c or omega_c non-finite; one sum checks all runs.
            health = v_c + w_c + out.v + out.omega
            if not isfinite(float(health.sum())):
                new = ~np.isfinite(health) & (failed_step < 0)
                if new.any():
                    _record_failures(failed_step, messages, new, k, ts[k], xe, ps, ctrl.lam)
                    if (failed_step >= 0).all():
                        break
            sq_xy += xe * xe + ye * ye
            sq_th += te * te
            maximum(mx_v, absolute(v_c), out=mx_v)
            maximum(mx_w, absolute(w_c), out=mx_w)
            if k:
                tv_v += absolute(v_c - prev_v)
                tv_w += absolute(w_c - prev_w)
            prev_v, prev_w = v_c, w_c
            if series is not None:
                row = (
                    ts[k], x, y, th, xr[k], yr[k], thr[k], vr[k], wr[k], xe, ye, te,
                    np.hypot(xe, ye), v_c, w_c, out.v, out.omega, v_c - out.v, w_c - out.omega,
                    cmd.sigma1, cmd.sigma2, cmd.sigma1_star, cmd.sigma2_star, cmd.comp1,
                    cmd.comp2, *cmd.extra, *out.extra,
                )  # fmt: skip
                for j, value in enumerate(row):
                    series[k, j] = value
            ps = nxt
            if progress is not None and (k + 1) % 500 == 0:
                progress(k + 1)
    duration = dt * n
    metrics = {
        "rms_xy_e": np.sqrt(sq_xy / n),
        "rms_theta_e": np.sqrt(sq_th / n),
        "chattering_v_c": tv_v / duration,
        "chattering_omega_c": tv_w / duration,
        "max_abs_v_c": mx_v,
        "max_abs_omega_c": mx_w,
    }
    bad = failed_step >= 0
    for m in metrics.values():
        m[bad] = np.nan
    if progress is not None:
        progress(n)
    wall = time.perf_counter() - started
    return BatchResult(exps, columns, metrics, failed_step, messages, wall, series)


def _record_failures(
    failed_step: np.ndarray,
    messages: list[str],
    bad: np.ndarray,
    k: int,
    t: float,
    xe: np.ndarray,
    ps: Any,
    lam: Any,
) -> None:
    """Mark the runs `bad` (newly non-finite at step k) as failed, saying where and why."""
    margin = np.broadcast_to(singular_margin(xe, lam), bad.shape)
    tol = np.broadcast_to(SINGULAR_FRACTION * np.asarray(lam[2]), bad.shape)
    pose = [np.broadcast_to(a, bad.shape) for a in (ps.x, ps.y, ps.theta)]
    for i in np.flatnonzero(bad):
        where = f"t={t:.4f} s, pose=({pose[0][i]:.6g}, {pose[1][i]:.6g}, {pose[2][i]:.6g})"
        if np.isfinite(margin[i]) and abs(margin[i]) < tol[i]:
            what = f"x_e={xe[i]:.6g}: Lambda2*x_e + Lambda3 in (18) = {margin[i]:.3g} is singular"
        else:
            what = "the state is not finite"
        failed_step[i] = k
        messages[i] = f"{where}, {what}"
