"""The batch engine: N runs of one experiment advanced in lockstep on numpy arrays.

Every scenario, plant, controller and disturbance the single-run simulator
(`afvsc_cli/sim/simulator.py`) runs. The runs of one batch share their structure: the
trajectory, the sampling grid, the control period and command delay, the scenario, and the
shape of every model (controller, plant or firmware, command link: which fields are set,
the fuzzy partitions); every number of those models may differ per run. The engine builds
each run's models with the simulator's own builders, stacks their numbers into arrays of
runs (`stack`) and calls the same controller and model code with `ops=ARRAY`, in the
simulator's step order. Each run draws its own per-step disturbances from its own seed
with the simulator's function (`disturbance_table`). Summaries are streamed; the full time
series is kept only when asked. A run that reaches the singular region of (18) or a
non-finite value is marked failed from that step on, never averaged.
"""

from __future__ import annotations

import json
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, is_dataclass, replace
from math import isfinite
from typing import Any

import numpy as np
from pydantic import BaseModel

from ..config import Experiment
from ..control.membership import Partition
from ..control.registry import build_controller
from ..control.sliding_surfaces import SINGULAR_FRACTION, singular_margin
from ..errors import ConfigError, SimulationError
from ..model.command_link import CommandLink
from ..model.command_timing import draw_timing
from ..model.disturbances import active_sources, disturbance_table
from ..model.firmware import SimulatedFirmware
from ..model.plant import PlantOutput, StepDisturbance, build_plant
from ..model.posture import pose_from_error, posture_error
from ..model.trajectory import reference
from ..ops import ARRAY
from .simulator import COLUMNS, REALISTIC_COLUMNS, SimulationResult, realistic_plant_columns
from .summary import LOST_BOUND, LOST_TIME

# The keys whose effect the simulator's loops implement themselves (everything else acts
# through the models the engine shares). A key added later is not covered until the
# engine's loop implements it too.
_LOOP_KEYS: dict[str, frozenset[str]] = {
    where: frozenset(keys.split())
    for where, keys in {
        "": "name trajectory sampling robot plant scenario realistic disturbances controllers "
        "run_robot robot_settings",
        "sampling": "dt duration control_period command_delay",
        "realistic": "firmware quantise_commands feedback",
    }.items()
}

METRICS: tuple[str, ...] = (
    "rms_xy_e",
    "rms_theta_e",
    "chattering_v_c",
    "chattering_omega_c",
    "max_abs_v_c",
    "max_abs_omega_c",
)
# also in every run's summary (sim/summary.py): whether it lost the trajectory
RUN_METRICS: tuple[str, ...] = (*METRICS, "off_track_time", "lost")

# Per-step disturbance tables are held whole for a batch: at most this many bytes.
DISTURBANCE_BYTES = 64 * 2**20
_SOURCE_COLUMNS = ((0, 1), (2, 3), (4,))  # StepDisturbance fields of each source


def check_supported(experiment: Experiment) -> None:
    """Raise ConfigError naming what the batch engine does not cover (then use simulate())."""
    _check(experiment)


def batch_key(experiment: Experiment) -> str:
    """Equal for experiments that can share one batch: the same structure (see above)."""
    return json.dumps(_structure(experiment), sort_keys=True)


def supported_key(experiment: Experiment, memo: dict[int, Any] | None = None) -> str:
    """check_supported and batch_key at once; pass one `memo` dict for many experiments
    (configuration sections they share are then looked at once)."""
    _check(experiment)
    return json.dumps(_structure(experiment, memo=memo), sort_keys=True)


def runs_per_batch(experiment: Experiment) -> int | None:
    """How many runs of this experiment one batch may hold (None: no limit of its own):
    the per-step disturbance tables are bounded by DISTURBANCE_BYTES."""
    odometry = _odometry(experiment)
    width = sum(
        len(cols)
        for on, cols in zip(active_sources(experiment.disturbances, odometry), _SOURCE_COLUMNS)
        if on
    )
    if not width:
        return None
    return max(1, DISTURBANCE_BYTES // (8 * width * experiment.sampling.steps))


def _check(experiment: Experiment) -> None:
    if len(experiment.controllers) != 1:
        raise ConfigError("the batch engine runs one controller per run")
    data = experiment.as_dict()
    for where, known in _LOOP_KEYS.items():
        section = data if not where else data[where]
        for key in section:
            if key not in known:
                path = f"{where}.{key}" if where else key
                raise ConfigError(f"the batch engine does not cover {path}")


def _odometry(e: Experiment) -> Any:
    return e.realistic.firmware.odometry if e.scenario == "realistic" else None


def _models(e: Experiment) -> dict[str, Any]:
    """The run's models, built as the single-run simulator builds them."""
    ctrl = build_controller(e.controllers[0], e.command_limits)
    if e.scenario == "realistic":
        # the loop (the plant under the firmware) carries the disturbances; the firmware's
        # own step does not use them
        fw = SimulatedFirmware(e.robot, e.applied_firmware)
        loop = SimulatedFirmware(e.robot, e.applied_firmware, e.disturbances).loop
        link = CommandLink.from_experiment(e)
        return {"controller": ctrl, "firmware": fw, "loop": loop, "link": link}
    return {"controller": ctrl, "plant": build_plant(e.plant, e.robot, e.disturbances)}


def _structure(
    e: Experiment, models: dict[str, Any] | None = None, memo: dict[int, Any] | None = None
) -> dict[str, Any]:
    """What the runs of one batch share: everything but the models' numbers."""
    traj = e.trajectory.model_dump(mode="json")
    traj.pop("initial_error")
    return {
        "trajectory": traj,
        "grid": [e.sampling.dt, e.sampling.steps, e.substeps, e.control_period],
        "delay": e.command_delay,
        "scenario": e.scenario,
        "feedback": e.realistic.feedback if e.scenario == "realistic" else None,
        "sources": active_sources(e.disturbances, _odometry(e)),
        "models": shape(_models(e) if models is None else models, {} if memo is None else memo),
    }


def shape(obj: Any, memo: dict[int, Any] | None = None) -> Any:
    """The structure of a model with its numbers left out (fuzzy partitions kept whole):
    models of equal shape can be stacked. `memo` keeps the shapes of configuration
    sections (immutable) seen before, by identity."""
    memo = {} if memo is None else memo
    if isinstance(obj, BaseModel):
        seen = memo.get(id(obj))
        if seen is None or seen[0] is not obj:
            fs = {name: shape(getattr(obj, name), memo) for name in type(obj).model_fields}
            seen = memo[id(obj)] = (obj, {"type": type(obj).__name__, **fs})
        return seen[1]
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, int | float):
        return "#"
    if isinstance(obj, Partition):
        return list(obj.peaks)
    if isinstance(obj, tuple | list):
        return [type(obj).__name__, *(shape(v, memo) for v in obj)]
    if isinstance(obj, dict):
        return {k: shape(v, memo) for k, v in obj.items()}
    if is_dataclass(obj):
        fs = {f.name: shape(getattr(obj, f.name), memo) for f in fields(obj) if f.init}
        return {"type": type(obj).__name__, **fs}
    return repr(obj)


def stack(values: Sequence[Any]) -> Any:
    """One model of the runs' models (all of one shape): a number equal in every run stays a
    float, one that differs becomes an array of runs; dataclasses and pydantic models are
    rebuilt with their stacked fields."""
    first = values[0]
    if first is None or isinstance(first, bool | str | Partition):
        return first
    if isinstance(first, int | float):
        return first if all(v == first for v in values) else np.array(values, dtype=float)
    if isinstance(first, tuple | list):
        items = [stack(col) for col in zip(*values)]
        if all(a is b for a, b in zip(items, first)):
            return first
        if hasattr(first, "_fields"):  # a NamedTuple
            return type(first)(*items)
        return type(first)(items)
    if isinstance(first, dict):
        return {k: stack([v[k] for v in values]) for k in first}
    if is_dataclass(first) or isinstance(first, BaseModel):
        names = (
            [f.name for f in fields(first) if f.init]
            if is_dataclass(first)
            else list(type(first).model_fields)
        )
        changed = {}
        for name in names:
            col = [getattr(v, name) for v in values]
            s = stack(col)
            if s is not col[0]:
                changed[name] = s
        if not changed:
            return first
        if isinstance(first, BaseModel):
            return first.model_copy(update=changed)
        return replace(first, **changed)  # type: ignore[type-var]
    return first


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
        e = self.experiments[i]
        period = e.control_period if e.substeps > 1 else e.sampling.dt
        rows = e.control_steps
        out: dict[str, Any] = {m: float(self.metrics[m][i]) for m in RUN_METRICS}
        out.update(steps=rows, dt=e.sampling.dt, control_period=period, duration=period * rows)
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


def _disturbances(exps: Sequence[Experiment], n: int, dt: float) -> list[Any] | None:
    """Each run's per-step disturbances (its own streams), the active columns as arrays of
    (steps, runs); None when nothing acts per step."""
    first = exps[0]
    sources = active_sources(first.disturbances, _odometry(first))
    if not any(sources):
        return None
    cols = [c for on, cs in zip(sources, _SOURCE_COLUMNS) if on for c in cs]
    table = np.empty((len(cols), n, len(exps)))
    for i, e in enumerate(exps):
        t = disturbance_table(e.disturbances, n, dt, _odometry(e))
        assert t is not None
        table[:, :, i] = t[:, cols].T
    out: list[Any] = [_Zero()] * 5
    for j, c in enumerate(cols):
        out[c] = table[j]
    return out


def simulate_batch(
    experiments: Sequence[Experiment],
    keep_series: bool = False,
    progress: Callable[[int], None] | None = None,
    checked: bool = False,
) -> BatchResult:
    """Simulate every experiment (one controller each, one batch_key) in lockstep.

    `progress(steps_done)` is called every few hundred integration steps; `checked` says
    that the experiments are known to share one supported_key (a planned chunk).
    """
    started = time.perf_counter()
    exps = list(experiments)
    if not exps:
        raise ValueError("no experiments to simulate")
    unique = list({id(e): e for e in exps}.values())
    models = [_models(e) for e in unique]
    if not checked:
        _check(unique[0])
        memo: dict[int, Any] = {}
        keys = {
            json.dumps(_structure(e, mm, memo), sort_keys=True) for e, mm in zip(unique, models)
        }
        if len(keys) > 1:
            raise ValueError("the experiments of one batch must share one batch_key")
    by_id = {id(e): m for e, m in zip(unique, models)}
    return _lockstep(exps, stack([by_id[id(e)] for e in exps]), keep_series, progress, started)


def _lockstep(
    exps: list[Experiment],
    m: dict[str, Any],
    keep_series: bool,
    progress: Callable[[int], None] | None,
    started: float,
) -> BatchResult:
    """The simulator's loops (simulator._run_ideal, simulator._run_realistic) on arrays."""
    first, runs = exps[0], len(exps)
    dt, n_sub, n = first.sampling.dt, first.substeps, first.control_steps
    period = dt if n_sub == 1 else first.control_period
    t = np.arange(n) * (n_sub * dt)
    ref = reference(first.trajectory, t)
    ts, xr, yr, thr, vr, wr = (a.tolist() for a in (t, ref.x, ref.y, ref.theta, ref.v, ref.omega))
    realistic = first.scenario == "realistic"
    ctrl = m["controller"]
    err = np.array([e.trajectory.initial_error for e in exps], dtype=float).T
    start = pose_from_error(xr[0], yr[0], thr[0], err[0], err[1], err[2], ARRAY)
    robot: _Realistic | _Ideal = (_Realistic if realistic else _Ideal)(exps, m, start)
    columns = COLUMNS + ctrl.extra_columns + robot.columns
    cs: Any = ctrl.initial_state(ARRAY, np.zeros(runs))
    series = np.empty((n, len(columns), runs)) if keep_series else None
    zero = np.zeros(runs)
    sq_xy, sq_th, tv_v, tv_w, mx_v, mx_w, off = (zero.copy() for _ in range(7))
    failed_step = np.full(runs, -1)
    messages = [""] * runs
    prev_v = prev_w = zero
    maximum, absolute = np.maximum, np.abs
    with np.errstate(all="ignore"):
        for j in range(n):
            (x, y, th), p = robot.measured(), robot.true_state()
            xt, yt, tht = p.x, p.y, p.theta
            xe, ye, te = posture_error(x, y, th, xr[j], yr[j], thr[j], ARRAY)  # (7)
            cmd, cs = ctrl.step(cs, xe, ye, te, vr[j], wr[j], period, ARRAY)
            v_c, w_c = cmd.v_c, cmd.omega_c
            out, wire = robot.advance(j, v_c, w_c)
            if realistic:
                xet, yet, tet = posture_error(xt, yt, tht, xr[j], yr[j], thr[j], ARRAY)
            else:
                xet, yet, tet = xe, ye, te
            # A non-finite pose makes v_c or omega_c non-finite; one sum checks all runs.
            health = v_c + w_c + out.v + out.omega + xt + yt + tht
            if not isfinite(float(health.sum())):
                new = ~np.isfinite(health) & (failed_step < 0)
                if new.any():
                    _record_failures(failed_step, messages, new, j, ts[j], xe, p, ctrl.lam)
                    if (failed_step >= 0).all():
                        break
            sq_xy += xet * xet + yet * yet
            off += np.hypot(xet, yet) > LOST_BOUND  # rows off the track (sim/summary.py)
            sq_th += tet * tet
            maximum(mx_v, absolute(v_c), out=mx_v)
            maximum(mx_w, absolute(w_c), out=mx_w)
            if j:
                tv_v += absolute(v_c - prev_v)
                tv_w += absolute(w_c - prev_w)
            prev_v, prev_w = v_c, w_c
            if series is not None:
                row = (
                    ts[j], x, y, th, xr[j], yr[j], thr[j], vr[j], wr[j], xe, ye, te,
                    np.hypot(xe, ye), v_c, w_c, out.v, out.omega, v_c - out.v, w_c - out.omega,
                    cmd.sigma1, cmd.sigma2, cmd.sigma1_star, cmd.sigma2_star, cmd.comp1,
                    cmd.comp2, *cmd.extra, *out.extra,
                )  # fmt: skip
                if realistic:
                    row += (xt, yt, tht, xet, yet, tet, np.hypot(xet, yet), *wire)
                for c, value in enumerate(row):
                    series[j, c] = value
            if progress is not None and ((j + 1) * n_sub) % 500 < n_sub:
                progress((j + 1) * n_sub)
    duration = period * n
    metrics = {
        "rms_xy_e": np.sqrt(sq_xy / n),
        "rms_theta_e": np.sqrt(sq_th / n),
        "chattering_v_c": tv_v / duration,
        "chattering_omega_c": tv_w / duration,
        "max_abs_v_c": mx_v,
        "max_abs_omega_c": mx_w,
        "off_track_time": period * off,
    }
    metrics["lost"] = (metrics["off_track_time"] > LOST_TIME).astype(float)
    bad = failed_step >= 0
    for a in metrics.values():
        a[bad] = np.nan
    if progress is not None:
        progress(n * n_sub)
    wall = time.perf_counter() - started
    return BatchResult(exps, columns, metrics, failed_step, messages, wall, series)


class _Ideal:
    """simulator._run_ideal's plant side on arrays: command delay, then the plant at dt."""

    def __init__(self, exps: list[Experiment], m: dict[str, Any], start: Any) -> None:
        first = exps[0]
        self.plant, self.n_sub, self.dt = m["plant"], first.substeps, first.sampling.dt
        self.state: Any = self.plant.initial_state(*start)
        self.dist = _disturbances(exps, first.control_steps * self.n_sub, self.dt)
        self.pending: deque[tuple[Any, Any]] = deque([(0.0, 0.0)] * first.command_delay)
        self.columns: tuple[str, ...] = self.plant.extra_columns

    def true_state(self) -> Any:
        return self.state

    def measured(self) -> tuple[Any, Any, Any]:
        return self.state.x, self.state.y, self.state.theta

    def advance(self, j: int, v_c: Any, w_c: Any) -> tuple[Any, tuple[Any, ...]]:
        """Apply the command of control step j: the output over its first integration step,
        and what the realistic scenario logs of the command sent (nothing here)."""
        applied = (v_c, w_c)
        if self.pending:  # the robot starts at rest and executes zero until the first arrives
            self.pending.append(applied)
            applied = self.pending.popleft()
        return _integrate(self, self.plant.step, j, *applied), ()


class _Realistic:
    """simulator._run_realistic's robot side on arrays: VEL/RVEL in protocol units, each
    run's own timing (delay, phase, late cycles), then the firmware (per cycle on the
    kinematic drive, at dt on the dynamic); the controller sees odometry or the truth."""

    def __init__(self, exps: list[Experiment], m: dict[str, Any], start: Any) -> None:
        first, runs = exps[0], len(exps)
        self.fw, self.loop, self.link = m["firmware"], m["loop"], m["link"]
        n = first.control_steps
        self.n_sub, self.dt = self.fw.steps_per_cycle(
            first.substeps, first.sampling.dt, first.control_period
        )
        self.odometric = first.realistic.feedback == "odometry"
        self.state: Any = self.fw.initial_state(*start)
        self.dist = _disturbances(exps, n * self.n_sub, self.dt)
        timings = [
            draw_timing(
                e.realistic.firmware.timing, e.disturbances.seed, n, self.n_sub, e.command_delay
            )
            for e in exps
        ]  # each run's own draws, as the single-run simulator makes them
        self.late = np.array([t.late for t in timings], dtype=int).T  # (cycles, runs)
        self.switch = np.array([t.switch for t in timings]).T
        self.delay, self.runs = first.command_delay, np.arange(runs)
        self.sent = np.zeros((n, 2, runs))
        self.in_force: tuple[Any, Any] = (np.zeros(runs), np.zeros(runs))  # at rest
        self.columns = realistic_plant_columns(first) + REALISTIC_COLUMNS

    def true_state(self) -> Any:
        return self.state.plant

    def measured(self) -> tuple[Any, Any, Any]:
        if self.odometric:
            return self.fw.odometry_pose(self.state, ARRAY)
        p = self.state.plant
        return p.x, p.y, p.theta

    def advance(self, j: int, v_c: Any, w_c: Any) -> tuple[Any, tuple[Any, ...]]:
        """As _Ideal.advance, with the velocities the SIP of t_j reports; logs the command
        in force after the cycle's switch (VEL, RVEL)."""
        reported = self.fw.reported_velocities(self.state)
        self.sent[j, 0], self.sent[j, 1] = self.link.to_wire(v_c, w_c, ARRAY)
        k = j - self.delay - self.late[j]  # the cycle whose command takes over (< 0: none)
        fresh = self.sent[np.maximum(k, 0), :, self.runs]  # (runs, 2)
        new = tuple(np.where(k >= 0, fresh[:, c], self.in_force[c]) for c in range(2))
        switch, extra = self.switch[j], ()
        for i in range(self.n_sub):
            before = i < switch
            va, wa = self.link.to_si(
                *(np.where(before, old, now) for old, now in zip(self.in_force, new))
            )
            k0 = j * self.n_sub + i
            d = None if self.dist is None else StepDisturbance(*[c[k0] for c in self.dist])
            o, self.state = self.fw.step(self.state, va, wa, self.dt, self.loop, ARRAY, d)
            if i == 0:
                extra = o.extra
        self.in_force = (new[0], new[1])
        return PlantOutput(reported[0], reported[1], extra), new


def _integrate(robot: _Ideal | _Realistic, step: Any, j: int, va: Any, wa: Any) -> Any:
    """The substeps of control step j at dt with (va, wa) held; the first step's output."""
    out = None
    for k in range(j * robot.n_sub, (j + 1) * robot.n_sub):
        d = None if robot.dist is None else StepDisturbance(*[c[k] for c in robot.dist])
        o, robot.state = step(robot.state, va, wa, robot.dt, ARRAY, d)
        out = o if out is None else out
    return out


class _Zero:
    """Indexes to 0.0 at every step: a source that does not act."""

    def __getitem__(self, k: int) -> float:
        return 0.0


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
