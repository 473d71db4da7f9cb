"""ARIA-style odometry from SIPs (docs/protocol.md section 7.1), in SI units.

Positions are 15-bit counters read as deltas (a delta beyond +-0x1000 units is a wrap),
heading deltas are normalised into [-pi, pi) before they are added. The first SIP maps onto
the pose (0, 0, 0), as ARIA maps it onto its current pose. theta is the integrated
(unwrapped) heading, like the simulator's `theta` column.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .sip import ModelFactors, Sip

POSITION_MASK = 0x7FFF
POSITION_WRAP = 0x8000
WRAP_THRESHOLD = 0x1000


def position_delta(new: int, old: int) -> int:
    """Signed change of a 15-bit position counter, assuming |change| < 0x1000 units."""
    d = (new & POSITION_MASK) - (old & POSITION_MASK)
    if d > WRAP_THRESHOLD:
        d -= POSITION_WRAP
    elif d < -WRAP_THRESHOLD:
        d += POSITION_WRAP
    return d


def heading_delta(new: int, old: int, angle_conv: float) -> float:
    """Change of heading in radians, normalised into [-pi, pi)."""
    d = (new - old) * angle_conv
    return (d + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class SipOdometry:
    """Accumulated pose x, y [m], theta [rad] and the last raw counters."""

    factors: ModelFactors
    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0
    last: tuple[int, int, int] | None = None

    def update(self, sip: Sip) -> SipOdometry:
        """The odometry after this SIP (the first SIP only sets the reference counters)."""
        raw = (sip.x & POSITION_MASK, sip.y & POSITION_MASK, sip.th)
        if self.last is None:
            return SipOdometry(self.factors, self.x, self.y, self.theta, raw)
        f, (lx, ly, lth) = self.factors, self.last
        return SipOdometry(
            f,
            self.x + 1e-3 * f.dist_conv * position_delta(raw[0], lx),
            self.y + 1e-3 * f.dist_conv * position_delta(raw[1], ly),
            self.theta + heading_delta(raw[2], lth, f.angle_conv),
            raw,
        )


def velocities(sip: Sip, factors: ModelFactors) -> tuple[float, float]:
    """(v [m/s], omega [rad/s]): wheel mean, and rot_vel if sent, else the wheel difference."""
    v_left, v_right = factors.vel_conv * sip.left, factors.vel_conv * sip.right  # mm/s
    v = 0.5e-3 * (v_left + v_right)
    if sip.rot_vel is not None:
        return v, math.radians(sip.rot_vel / 10.0)
    return v, 0.5 * (v_right - v_left) * factors.diff_conv
