"""Robot plant models: kinematics (1) and dynamics (2) under the firmware's PD loop (4)-(5).

Dynamics in the Fierro-Lewis form for a differential drive with the centre of mass a
distance d ahead of the axle (paper-notes item 5): M_bar = diag(m, I),
C_bar = [[0, -m d w], [m d w, 0]], D_bar = (1/r) [[1, 1], [b, -b]], tau = [tau_R, tau_L].
A plant is `step(state, v_c, omega_c, dt) -> (PlantOutput, next_state)`: the output holds
the velocities executed over [t_k, t_k + dt) and the next state is at t_k + dt (forward Euler).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

from .config import DynamicPlant, KinematicPlant, Plant, Robot
from .ops import SCALAR, Ops


class PlantState(NamedTuple):
    x: Any
    y: Any
    theta: Any
    v: Any = 0.0
    omega: Any = 0.0
    filter_v: Any = 0.0  # state of the PD's derivative filter eta/(s + eta) (5)
    filter_omega: Any = 0.0


class PlantOutput(NamedTuple):
    v: Any
    omega: Any
    extra: tuple[Any, ...] = ()


def integrate_pose(
    x: Any, y: Any, theta: Any, v: Any, omega: Any, dt: float, ops: Ops
) -> tuple[Any, Any, Any]:
    """One forward-Euler step of q_dot = S(q) v (1)."""
    return x + dt * v * ops.cos(theta), y + dt * v * ops.sin(theta), theta + dt * omega


@dataclass(frozen=True)
class Kinematic:
    """The robot executes v_c exactly (1)."""

    extra_columns: tuple[str, ...] = ()

    def initial_state(self, x: Any, y: Any, theta: Any) -> PlantState:
        return PlantState(x, y, theta)

    def step(
        self, s: PlantState, v_c: Any, omega_c: Any, dt: float, ops: Ops = SCALAR
    ) -> tuple[PlantOutput, PlantState]:
        x, y, th = integrate_pose(s.x, s.y, s.theta, v_c, omega_c, dt, ops)
        return PlantOutput(v_c, omega_c), PlantState(x, y, th, v_c, omega_c)


def dynamic_constants(robot: Robot, config: DynamicPlant) -> tuple[float, ...]:
    """The numbers the dynamic step uses, in its order: kp_v, kd_v eta_v, eta_v, kp_omega,
    kd_omega eta_omega, eta_omega, m, I, r, b, d, max wheel torque, v(0), omega(0)."""
    p, rb = config, robot
    gains = (
        p.kp_v,
        p.kd_v * p.eta_v,
        p.eta_v,
        p.kp_omega,
        p.kd_omega * p.eta_omega,
        p.eta_omega,
    )
    body = (rb.mass, rb.inertia, rb.wheel_radius, rb.half_wheel_separation, rb.com_offset)
    return gains + body + (rb.max_wheel_torque, *p.initial_velocity)


@dataclass(frozen=True)
class Dynamic:
    """(1)-(2) with the PD (5) on v_e = v_c - v; its output is an acceleration or a force.

    `constants` defaults to `dynamic_constants(robot, config)` (plain floats: the step is the
    hot path); a batch of runs passes them as arrays of runs instead.
    """

    robot: Robot
    config: DynamicPlant
    constants: tuple[Any, ...] = field(default=(), repr=False)
    extra_columns: tuple[str, ...] = ("tau_r", "tau_l")

    def __post_init__(self) -> None:
        if not self.constants:
            object.__setattr__(self, "constants", dynamic_constants(self.robot, self.config))

    def initial_state(self, x: Any, y: Any, theta: Any) -> PlantState:
        v0, w0 = self.constants[12:]
        return PlantState(x, y, theta, v0 + 0.0 * x, w0 + 0.0 * x, 0.0 * x, 0.0 * x)

    def step(
        self, s: PlantState, v_c: Any, omega_c: Any, dt: float, ops: Ops = SCALAR
    ) -> tuple[PlantOutput, PlantState]:
        p = self.config
        kpv, kdv, etav, kpw, kdw, etaw, m, inertia, r, b, d, lim, _, _ = self.constants
        v, w = s.v, s.omega
        ev, ew = v_c - v, omega_c - w
        # (5): u = kp e + kd eta (e - z), z = eta/(s + eta) e the filtered error
        uv = kpv * ev + kdv * (ev - s.filter_v)
        uw = kpw * ew + kdw * (ew - s.filter_omega)
        coriolis_v, coriolis_w = -m * d * w * w, m * d * w * v  # C_bar v
        if p.pd_output == "acceleration":  # computed torque: D_bar tau = M_bar u + C_bar v
            force, torque = m * uv + coriolis_v, inertia * uw + coriolis_w
        else:  # (4) read literally: D_bar tau = u
            force, torque = uv, uw
        tau_r = 0.5 * r * (force + torque / b)  # tau = D_bar^-1 [force, torque]
        tau_l = 0.5 * r * (force - torque / b)
        if p.saturate_torque:
            tau_r, tau_l = ops.clip(tau_r, -lim, lim), ops.clip(tau_l, -lim, lim)
        force, torque = (tau_r + tau_l) / r, b * (tau_r - tau_l) / r  # D_bar tau
        v_dot = (force - coriolis_v) / m  # (2): M_bar v_dot + C_bar v = D_bar tau
        w_dot = (torque - coriolis_w) / inertia
        x, y, th = integrate_pose(s.x, s.y, s.theta, v, w, dt, ops)
        nxt = PlantState(
            x,
            y,
            th,
            v + dt * v_dot,
            w + dt * w_dot,
            s.filter_v + dt * etav * (ev - s.filter_v),
            s.filter_omega + dt * etaw * (ew - s.filter_omega),
        )
        return PlantOutput(v, w, (tau_r, tau_l)), nxt


PlantModel = Kinematic | Dynamic


def build_plant(config: Plant, robot: Robot) -> PlantModel:
    if isinstance(config, KinematicPlant):
        return Kinematic()
    return Dynamic(robot=robot, config=config)
