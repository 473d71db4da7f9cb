"""Commands as the robot protocol carries them: VEL in mm/s and RVEL in deg/s.

In the realistic scenario a command leaves the client as whole mm/s and deg/s (ARIA sends
VEL and RVEL as integers, docs/protocol.md section 6), clamped to the
firmware's caps as whole units (2000 mm/s, 99 deg/s for the AMRISim PowerBot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..config import Realistic
from ..ops import SCALAR, Ops

_DEG = 180.0 / math.pi


def round_half_away(x: Any, ops: Ops = SCALAR) -> Any:
    """Nearest whole number, halves away from zero."""
    return ops.sign(x) * ops.floor(abs(x) + 0.5)


@dataclass(frozen=True)
class CommandLink:
    """Client side of the link: SI commands to protocol units and back."""

    quantise: bool
    max_vel: float  # mm/s
    max_rvel: float  # deg/s

    @classmethod
    def from_config(cls, r: Realistic) -> CommandLink:
        fw = r.firmware
        vel, rvel = fw.max_v * 1000.0, fw.max_omega * _DEG
        if r.quantise_commands:
            vel, rvel = float(math.floor(vel)), float(math.floor(rvel))
        return cls(r.quantise_commands, vel, rvel)

    def to_wire(self, v_c: Any, omega_c: Any, ops: Ops = SCALAR) -> tuple[Any, Any]:
        """(VEL mm/s, RVEL deg/s) as sent, whole numbers when quantised, within the caps."""
        vel, rvel = v_c * 1000.0, omega_c * _DEG
        if self.quantise:
            vel, rvel = round_half_away(vel, ops), round_half_away(rvel, ops)
        return (
            ops.clip(vel, -self.max_vel, self.max_vel),
            ops.clip(rvel, -self.max_rvel, self.max_rvel),
        )

    @staticmethod
    def to_si(vel: Any, rvel: Any) -> tuple[Any, Any]:
        """What the firmware makes of VEL and RVEL: m/s and rad/s."""
        return vel / 1000.0, rvel / _DEG
