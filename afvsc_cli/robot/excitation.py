"""The scripted excitation of `afvsc probe`: one velocity command per robot cycle. Pure.

Parts, each ending at rest: steps up and down of omega and of v, reversals of each (the
command jumps to the opposite sign), chatter (omega alternating sign every cycle), a
rotation above the robot's own cap, and a seeded random schedule that is then played back
reversed with its signs flipped, so the robot retraces its path. Rotations are in place;
translations go forward and back by the same command, so the robot stays within about a
metre of where it started.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PARTS = (
    "rotation-steps",
    "rotation-reversal",
    "chatter",
    "rotation-cap",
    "translation-steps",
    "translation-reversal",
    "random",
)
START_REST = 1.0  # s at rest before the first part
RANDOM_SEGMENTS = 12  # segments drawn, then played back reversed
RANDOM_DURATION = (0.3, 1.0)  # s, range of one random segment


@dataclass(frozen=True)
class Limits:
    """Amplitudes: v and omega of the steps, and the rotation commanded above the cap."""

    v: float  # m/s
    omega: float  # rad/s
    omega_beyond: float  # rad/s, above the robot's cap


@dataclass(frozen=True)
class Excitation:
    """Per cycle k (from the first kept SIP): the command and the part it belongs to."""

    cycle: float  # s
    v: np.ndarray  # m/s
    omega: np.ndarray  # rad/s
    part: np.ndarray  # index into `parts`
    parts: tuple[str, ...]

    @property
    def cycles(self) -> int:
        return len(self.v)

    @property
    def duration(self) -> float:
        return self.cycles * self.cycle

    def command(self, k: int) -> tuple[float, float, int]:
        """(v, omega, part index) for cycle k; at rest after the end."""
        if k >= self.cycles:
            return 0.0, 0.0, len(self.parts) - 1
        return float(self.v[k]), float(self.omega[k]), int(self.part[k])


Segment = tuple[float, float, float]  # duration s, v m/s, omega rad/s


def part_segments(
    name: str, limits: Limits, rng: np.random.Generator, cycle: float
) -> list[Segment]:
    """The segments of one part; every part ends with its command at zero."""
    a, b = limits.omega, limits.v
    if name == "rotation-steps":
        return [(2.5, 0.0, a), (1.5, 0.0, a / 3), (2.0, 0.0, 0.0)]
    if name == "rotation-reversal":
        return [(2.0, 0.0, a), (2.0, 0.0, -a), (2.0, 0.0, 0.0)]
    if name == "chatter":
        flips = [
            (cycle, 0.0, (a / 2) * (1 if i % 2 == 0 else -1)) for i in range(round(3.0 / cycle))
        ]
        return [*flips, (1.5, 0.0, 0.0)]
    if name == "rotation-cap":
        return [(3.0, 0.0, limits.omega_beyond), (2.5, 0.0, 0.0)]
    if name == "translation-steps":
        return [(2.0, b, 0.0), (1.5, b / 3, 0.0), (1.5, 0.0, 0.0),
                (2.0, -b, 0.0), (1.5, -b / 3, 0.0), (1.5, 0.0, 0.0)]  # fmt: skip
    if name == "translation-reversal":
        return [(2.0, b, 0.0), (2.0, -b, 0.0), (1.5, 0.0, 0.0)]
    if name == "random":
        n = RANDOM_SEGMENTS
        steps = np.round(rng.uniform(*RANDOM_DURATION, n) / cycle) * cycle
        v = rng.uniform(-b, b, n)
        w = rng.uniform(-a, a, n)
        there = [(float(d), float(x), float(y)) for d, x, y in zip(steps, v, w)]
        back = [(d, -x, -y) for d, x, y in reversed(there)]  # retrace the path
        return [*there, *back, (2.0, 0.0, 0.0)]
    raise ValueError(f"unknown part {name!r} (known: {', '.join(PARTS)})")


def excitation(parts: tuple[str, ...], limits: Limits, seed: int, cycle: float) -> Excitation:
    """The schedule of the given parts in order, after START_REST at rest, sampled per cycle."""
    rng = np.random.default_rng(seed)
    v: list[float] = []
    w: list[float] = []
    which: list[int] = []
    rest = round(START_REST / cycle)
    v += [0.0] * rest
    w += [0.0] * rest
    which += [0] * rest
    for i, name in enumerate(parts):
        for duration, sv, sw in part_segments(name, limits, rng, cycle):
            n = max(1, round(duration / cycle))
            v += [sv] * n
            w += [sw] * n
            which += [i] * n
    return Excitation(cycle, np.array(v), np.array(w), np.array(which, dtype=int), parts)
