"""One 50 s run (10,000 steps) per controller: our simulator against python-control and scipy.

Run: python benchmarks/bench_peers.py [CONFIG] (needs the bench extra: pip install -e '.[bench]').

The same closed loop three ways:
- ours: afvsc_cli.sim.simulator.simulate (forward Euler, the controller sampled every dt);
- python-control: the closed loop as a discrete-time NonlinearIOSystem (dt = 5 ms) whose
  update function is one step of the same controller and plant code, simulated by
  control.input_output_response with the reference as its input;
- scipy: the controller held over each period (zero-order hold) and the plant integrated in
  continuous time by solve_ivp (RK45, rtol 1e-6, atol 1e-9) over each period; its vector
  field is the plant's own (a forward-Euler step with dt = 1 minus the state).
Prints wall times (best of a few), speed-ups and the RMS of each (python-control must agree
with ours to rounding; scipy differs by forward Euler's discretisation error of the plant),
and, for scale, the wall time per run of our batch engine running 1,000 such runs at once.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from afvsc_cli.config import load_experiment
from afvsc_cli.control.registry import build_controller
from afvsc_cli.model.plant import PlantState, build_plant
from afvsc_cli.model.posture import pose_from_error, posture_error
from afvsc_cli.model.trajectory import reference
from afvsc_cli.sim.batch import simulate_batch
from afvsc_cli.sim.metrics import rms
from afvsc_cli.sim.simulator import simulate

ROOT = Path(__file__).resolve().parents[1]


class ClosedLoop:
    """The experiment's closed loop as a flat state vector: plant state, then controller state."""

    def __init__(self, exp: Any) -> None:
        self.ctrl = build_controller(exp.controllers[0])
        self.plant = build_plant(exp.plant, exp.robot)
        self.dt, self.n = exp.sampling.dt, exp.sampling.steps
        self.t = np.arange(self.n) * self.dt
        ref = reference(exp.trajectory, self.t)
        self.ref = np.vstack([ref.x, ref.y, ref.theta, ref.v, ref.omega])
        pose = pose_from_error(ref.x[0], ref.y[0], ref.theta[0], *exp.trajectory.initial_error)
        ps = self.plant.initial_state(*(float(p) for p in pose))
        self.m = len(self.ctrl.extra_columns) // 2
        self.x0 = np.array([*ps, *[0.0] * (2 * self.m)])

    def split(self, x: list[float]) -> tuple[PlantState, Any]:
        ps = PlantState(*x[:7])
        cs = (x[7 : 7 + self.m], x[7 + self.m :]) if self.m else ()
        return ps, cs

    def command(self, x: list[float], u: list[float]) -> tuple[Any, Any]:
        ps, cs = self.split(x)
        xe, ye, te = posture_error(ps.x, ps.y, ps.theta, u[0], u[1], u[2])
        return self.ctrl.step(cs, xe, ye, te, u[3], u[4], self.dt)

    def update(self, t: float, x: np.ndarray, u: np.ndarray, params: Any = None) -> list[float]:
        """x[k+1]: one step of the controller and the plant (python-control's updfcn)."""
        xs, us = x.tolist(), u.tolist()
        cmd, cs = self.command(xs, us)
        _, ps = self.plant.step(self.split(xs)[0], cmd.v_c, cmd.omega_c, self.dt)
        return [*ps, *(v for part in cs for v in part)]

    def output(self, t: float, x: np.ndarray, u: np.ndarray, params: Any = None) -> list[float]:
        """xy_e and theta_e (python-control's outfcn)."""
        xs, us = x.tolist(), u.tolist()
        xe, ye, te = posture_error(xs[0], xs[1], xs[2], us[0], us[1], us[2])
        return [math.hypot(xe, ye), te]


def run_control(loop: ClosedLoop) -> tuple[float, float]:
    import control

    sys_ = control.nlsys(
        loop.update, loop.output, inputs=5, outputs=2, states=len(loop.x0), dt=loop.dt
    )
    resp = control.input_output_response(sys_, loop.t, loop.ref, loop.x0)
    return rms(resp.outputs[0]), rms(resp.outputs[1])


def run_control_interconnect(loop: ClosedLoop) -> tuple[float, float]:
    """The idiomatic python-control model: robot and controller as two discrete-time
    systems joined by signal name with control.interconnect."""
    import control

    def robot_update(t: float, x: np.ndarray, u: np.ndarray, params: Any) -> list[float]:
        v_c, omega_c = u.tolist()
        return list(loop.plant.step(PlantState(*x.tolist()), v_c, omega_c, loop.dt)[1])

    def robot_output(t: float, x: np.ndarray, u: np.ndarray, params: Any) -> list[float]:
        return x[:3].tolist()

    def law(x: np.ndarray, u: np.ndarray) -> tuple[Any, Any, list[float]]:
        xs, us = x.tolist(), u.tolist()
        cs = (xs[: loop.m], xs[loop.m :]) if loop.m else ()
        xe, ye, te = posture_error(us[0], us[1], us[2], us[3], us[4], us[5])
        cmd, nxt = loop.ctrl.step(cs, xe, ye, te, us[6], us[7], loop.dt)
        return cmd, nxt, [math.hypot(xe, ye), te]

    def ctrl_update(t: float, x: np.ndarray, u: np.ndarray, params: Any) -> list[float]:
        return [v for part in law(x, u)[1] for v in part]

    def ctrl_output(t: float, x: np.ndarray, u: np.ndarray, params: Any) -> list[float]:
        cmd, _, errors = law(x, u)
        return [cmd.v_c, cmd.omega_c, *errors]

    refs = ["x_r", "y_r", "theta_r", "v_r", "omega_r"]
    robot = control.nlsys(robot_update, robot_output, inputs=["v_c", "omega_c"],
                          outputs=["x", "y", "theta"], states=7, dt=loop.dt, name="robot")  # fmt: skip
    states = {"states": 2 * loop.m} if loop.m else {}  # VSC (27) is a static law
    ctrl = control.nlsys(ctrl_update if loop.m else None, ctrl_output,
                         inputs=["x", "y", "theta", *refs], outputs=["v_c", "omega_c", "xy_e", "theta_e"],
                         dt=loop.dt, name="controller", **states)  # fmt: skip
    closed = control.interconnect([robot, ctrl], inputs=refs, outputs=["xy_e", "theta_e"])
    resp = control.input_output_response(closed, loop.t, loop.ref, loop.x0)
    return rms(resp.outputs[0]), rms(resp.outputs[1])


def run_solve_ivp(loop: ClosedLoop) -> tuple[float, float]:
    from scipy.integrate import solve_ivp

    x = loop.x0.tolist()
    xy, th = [], []
    for k in range(loop.n):
        u = loop.ref[:, k].tolist()
        xe, ye, te = posture_error(x[0], x[1], x[2], u[0], u[1], u[2])
        xy.append(math.hypot(xe, ye))
        th.append(te)
        cmd, cs = loop.command(x, u)
        held = (cmd.v_c, cmd.omega_c)

        def field(t: float, s: np.ndarray, held: tuple[float, float] = held) -> list[float]:
            state = PlantState(*s.tolist())
            _, nxt = loop.plant.step(state, held[0], held[1], 1.0)
            return [b - a for a, b in zip(state, nxt)]

        sol = solve_ivp(field, (0.0, loop.dt), x[:7], method="RK45", rtol=1e-6, atol=1e-9)
        x = [*sol.y[:, -1].tolist(), *(v for part in cs for v in part)]
    return rms(np.array(xy)), rms(np.array(th))


def best_of(fn: Any, arg: Any, repeat: int) -> tuple[float, Any]:
    """The shortest wall time of fn(arg) over `repeat` calls, and its result."""
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(arg)
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    exp = load_experiment(sys.argv[1] if len(sys.argv) > 1 else ROOT / "configs" / "eight.yaml")
    cols = [("ours s", 8, 3), ("batch/run s", 13, 4), ("control 1 sys", 15, 3), ("x", 6, 1), ("control 2 sys", 15, 3),
            ("x", 6, 1), ("solve_ivp s", 13, 3), ("x", 6, 1)]  # fmt: skip
    print(f"{'controller':<11}" + "".join(f"{c:>{w}}" for c, w, _ in cols)
          + f"{'RMS xy_e':>10}{'d(control)':>12}{'d(ivp)':>9}")  # fmt: skip
    for c in exp.controllers:
        run = exp.for_controller(c.name)
        loop = ClosedLoop(run)
        t_ours, res = best_of(simulate, run, 5)
        t_batch = best_of(simulate_batch, [run] * 1000, 1)[0] / 1000
        s = res.summary()
        ours = (s["rms_xy_e"], s["rms_theta_e"])
        t_c1, rms_c1 = best_of(run_control, loop, 2)
        t_c2, rms_c2 = best_of(run_control_interconnect, loop, 1)
        t_ivp, rms_ivp = best_of(run_solve_ivp, loop, 1)
        d_c = max(abs(a - b) for r in (rms_c1, rms_c2) for a, b in zip(r, ours))
        d_i = max(abs(a - b) for a, b in zip(rms_ivp, ours))
        cells = (t_ours, t_batch, t_c1, t_c1 / t_ours, t_c2, t_c2 / t_ours, t_ivp, t_ivp / t_ours)
        print(f"{c.name:<11}" + "".join(f"{v:>{w}.{d}f}" for v, (_, w, d) in zip(cells, cols))
              + f"{ours[0]:>10.5f}{d_c:>12.1e}{d_i:>9.1e}")  # fmt: skip
    print(
        "control 1 sys: the closed loop as one discrete-time nlsys (its update is our step code);"
    )
    print(
        "control 2 sys: robot and controller nlsys joined by control.interconnect; x: times ours;"
    )
    print("batch/run: our batch engine's wall time for 1,000 runs, divided by 1,000;")
    print("d: largest |RMS difference| from ours over xy_e and theta_e")


if __name__ == "__main__":
    main()
