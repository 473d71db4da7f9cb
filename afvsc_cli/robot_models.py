"""Each robot model's constants, as data: SIP units, geometry, firmware tops and defaults.

One frozen `RobotModel` per ARIA subclass, keyed by that name in `MODELS`. The SIP
conversion factors come from ARIA's parameter files (AriaCoda params/<subclass>.p), except
AngleConvFactor (below). Values that neither ARIA nor AMRISim gives are marked
`assumed` where they are set; docs/protocol.md section 8 lists where each CONFIG field comes
from. Conversions between SI units and the protocol's units are in `protocol_units`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import ProtocolError

# The files give 0.00153 and ARIA's built-in default is 0.001534, both meant as 2 pi/4096
# (the files' own comment); heading units are 1/4096 turn, so use that exactly (the three
# differ by at most 0.26 %), on the client and in the emulator alike.
ANGLE_CONV = 2.0 * math.pi / 4096.0


@dataclass(frozen=True)
class RobotModel:
    """One robot model: its SIP units (ARIA parameter file), geometry and firmware limits."""

    subclass: str
    dist_conv: float  # mm per position unit (DistConvFactor)
    diff_conv: float  # omega [rad/s] = (v_R - v_L)/2 * diff_conv [1/mm] (DiffConvFactor)
    max_velocity: float  # mm/s (MaxVelocity), ARIA's absolute cap without CONFIG
    max_rot_velocity: float  # deg/s (MaxRVelocity)
    angle_conv: float = ANGLE_CONV  # rad per heading unit
    vel_conv: float = 1.0  # mm/s per wheel-velocity unit (VelConvFactor)
    range_conv: float = 1.0  # mm per sonar unit (RangeConvFactor)
    vel2_divisor: float = 20.0  # mm/s per VEL2 unit (Vel2Divisor)
    baud: int = 9600  # ARIA connects at 9600 (-robotBaud) ...
    switch_baud: int = 38400  # ... then may switch (SwitchToBaudRate; not done here)
    battery_dv: int = 130  # nominal battery, decivolts (what the emulator reports)
    front_bumpers: int = 0  # bump-ring segments (NumFrontBumpers, NumRearBumpers)
    rear_bumpers: int = 0
    # CONFIG "tops" of acceleration and the motor PWM limit: in no public source for any
    # model, so assumed (the largest ramps an experiment may send, AMRISim's PWM 400).
    trans_accel_top: int = 5000  # mm/s^2, assumed
    rot_accel_top: int = 573  # deg/s^2 (10 rad/s^2), assumed
    pwm_max: int = 400  # assumed
    # b, m: half the wheel separation; DiffConvFactor is 1/b [1/mm], so b = 1/diff_conv to
    # the millimetre unless given (PowerBot 268.1 mm -> 0.268 m)
    half_wheel_separation: float = 0.0

    def __post_init__(self) -> None:
        if not self.half_wheel_separation:
            b = round(1.0 / self.diff_conv) / 1000.0
            object.__setattr__(self, "half_wheel_separation", b)

    @property
    def position_unit(self) -> float:
        """m per SIP position unit (to 12 decimals: 0.5813 mm is 0.0005813 m, not 0.0005813...01)."""
        return round(self.dist_conv / 1000.0, 12)


MODELS: dict[str, RobotModel] = {
    m.subclass: m
    for m in (
        RobotModel("powerbot", 0.5813, 0.00373, 2000, 360, battery_dv=240, front_bumpers=7,
                   rear_bumpers=5),
        RobotModel("powerbot-sh", 1.0, 0.00373, 2000, 360, battery_dv=240, front_bumpers=7,
                   rear_bumpers=5),
        RobotModel("p3dx", 0.485, 0.0056, 2200, 500),
        RobotModel("p3dx-sh", 1.0, 0.0056, 2200, 500),
        RobotModel("p3at", 0.465, 0.0034, 1200, 300),
        RobotModel("p3at-sh", 1.0, 0.0034, 1200, 300),
    )
}  # fmt: skip

POWERBOT = MODELS["powerbot"]  # the paper's robot, the default everywhere


def robot_model(name: str) -> RobotModel:
    """The model by ARIA subclass name (case-insensitive)."""
    try:
        return MODELS[name.lower()]
    except KeyError:
        known = ", ".join(MODELS)
        raise ProtocolError(f"unknown robot model {name!r} (known: {known})") from None
