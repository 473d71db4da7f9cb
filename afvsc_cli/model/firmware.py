"""The robot's own velocity handling (ARCOS-like firmware) on top of the dynamic plant.

A client sends velocity set-points (VEL, RVEL); the firmware caps them, ramps its internal
set-points toward them with the acceleration and deceleration limits (SETA, SETRA), and its
PD velocity loop (4)-(5) drives the body dynamics (2) with saturated wheel torques, and it
dead-reckons its pose from the wheel encoders (`wheel_odometry.py`). Payload, mass and inertia
mismatch and wheel slip come from an optional `Disturbances`, per-step disturbances (tau_p,
velocity sensor noise, odometric drift) as the `disturbance` argument of `step`. This is
the one robot model behind the emulator and the realistic scenario; units are SI.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

from ..config import Firmware as FirmwareConfig
from ..config import Robot
from ..config.scenarios import Disturbances
from ..ops import SCALAR, Ops
from .plant import Dynamic, PlantOutput, PlantState, StepDisturbance, true_body, wheel_slip
from .wheel_odometry import DeadReckoning, OdometryState


class FirmwareState(NamedTuple):
    plant: PlantState
    v_set: Any = 0.0  # ramped set-points the velocity loop tracks
    omega_set: Any = 0.0
    odometry: OdometryState | None = None  # None: no dead reckoning


def ramp(
    current: Any, target: Any, accel: float, decel: float, dt: float, ops: Ops = SCALAR
) -> Any:
    """Move `current` toward `target`: at most accel*dt while speeding up (|.| growing, same
    sign), at most decel*dt while slowing down or reversing."""
    speeding_up = ops.where(current * target >= 0.0, abs(target) > abs(current), False)
    step = ops.where(speeding_up, accel * dt, decel * dt)
    return ops.clip(target, current - step, current + step)


@dataclass(frozen=True)
class Firmware:
    """Set-point capping and ramping, then the PD loop and dynamics of `plant.Dynamic`."""

    robot: Robot
    config: FirmwareConfig
    disturbances: Disturbances | None = None  # payload, mismatch and slip of the plant
    odometer: DeadReckoning = field(init=False, repr=False)

    def __post_init__(self) -> None:
        odometer = DeadReckoning(self.config.odometry, self.robot.half_wheel_separation)
        object.__setattr__(self, "odometer", odometer)

    @property
    def loop(self) -> Dynamic:
        d = self.disturbances or Disturbances()
        return Dynamic(
            robot=self.robot,
            config=self.config.velocity_loop,
            true_body=true_body(self.robot, d),
            slip=wheel_slip(d),
        )

    def with_accelerations(self, **changes: float) -> Firmware:
        """A copy with new ramp limits (what SETA / SETRA do); keys as in the config."""
        return replace(self, config=self.config.model_copy(update=changes))

    def initial_state(self, x: Any, y: Any, theta: Any) -> FirmwareState:
        """At rest, set-points zero, odometry aligned with the given pose."""
        return FirmwareState(
            self.loop.initial_state(x, y, theta), odometry=self.odometer.initial_state(x, y, theta)
        )

    def step(
        self,
        s: FirmwareState,
        v_cmd: Any,
        omega_cmd: Any,
        dt: float,
        loop: Dynamic | None = None,
        ops: Ops = SCALAR,
        disturbance: StepDisturbance | None = None,
    ) -> tuple[PlantOutput, FirmwareState]:
        """Advance by dt with the commanded velocities; `loop` saves rebuilding the plant."""
        c = self.config
        v_target = ops.clip(v_cmd, -c.max_v, c.max_v)
        w_target = ops.clip(omega_cmd, -c.max_omega, c.max_omega)
        v_set = ramp(s.v_set, v_target, c.trans_accel, c.trans_decel, dt, ops)
        w_set = ramp(s.omega_set, w_target, c.rot_accel, c.rot_decel, dt, ops)
        out, plant = (loop or self.loop).step(s.plant, v_set, w_set, dt, ops, disturbance)
        odo = s.odometry
        if odo is not None:  # the encoders see the wheels' velocities over [t, t + dt)
            drift = 0.0 if disturbance is None else disturbance.heading_drift
            odo = self.odometer.step(odo, s.plant.v, s.plant.omega, dt, ops, drift)
        return out, FirmwareState(plant, v_set, w_set, odo)

    def odometry_pose(self, s: FirmwareState, ops: Ops = SCALAR) -> tuple[Any, Any, Any]:
        """The pose the robot reports (SIP units), or the true pose without odometry."""
        if s.odometry is None:
            return s.plant.x, s.plant.y, s.plant.theta
        return self.odometer.report(s.odometry, ops)
