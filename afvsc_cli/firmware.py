"""The robot's own velocity handling (ARCOS-like firmware) on top of the dynamic plant.

A client sends velocity set-points (VEL, RVEL); the firmware caps them, ramps its internal
set-points toward them with the acceleration and deceleration limits (SETA, SETRA), and its
PD velocity loop (4)-(5) drives the body dynamics (2) with saturated wheel torques. This is
the one robot model behind the emulator and the realistic scenario; units are SI.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, NamedTuple

from .config import Firmware as FirmwareConfig
from .config import Robot
from .ops import SCALAR, Ops
from .plant import Dynamic, PlantOutput, PlantState


class FirmwareState(NamedTuple):
    plant: PlantState
    v_set: Any = 0.0  # ramped set-points the velocity loop tracks
    omega_set: Any = 0.0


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

    @property
    def loop(self) -> Dynamic:
        return Dynamic(robot=self.robot, config=self.config.velocity_loop)

    def with_accelerations(self, **changes: float) -> Firmware:
        """A copy with new ramp limits (what SETA / SETRA do); keys as in the config."""
        return replace(self, config=self.config.model_copy(update=changes))

    def initial_state(self, x: Any, y: Any, theta: Any) -> FirmwareState:
        return FirmwareState(self.loop.initial_state(x, y, theta))

    def step(
        self,
        s: FirmwareState,
        v_cmd: Any,
        omega_cmd: Any,
        dt: float,
        loop: Dynamic | None = None,
        ops: Ops = SCALAR,
    ) -> tuple[PlantOutput, FirmwareState]:
        """Advance by dt with the commanded velocities; `loop` saves rebuilding the plant."""
        c = self.config
        v_target = ops.clip(v_cmd, -c.max_v, c.max_v)
        w_target = ops.clip(omega_cmd, -c.max_omega, c.max_omega)
        v_set = ramp(s.v_set, v_target, c.trans_accel, c.trans_decel, dt, ops)
        w_set = ramp(s.omega_set, w_target, c.rot_accel, c.rot_decel, dt, ops)
        out, plant = (loop or self.loop).step(s.plant, v_set, w_set, dt, ops)
        return out, FirmwareState(plant, v_set, w_set)
