"""The clock the robot code reads and waits on: the wall clock, or one running `rate` times
faster for the emulator and a client tried against it.

Every time the protocol code uses (time stamps, deadlines, sleeps, select timeouts) goes
through `CLOCK`. `AFVSC_CLOCK_RATE=N` in the environment makes `emulate-robot`, `run-robot`
and `probe` run N times faster than real time (the tests use it); the emulator and its client must be given
the same rate, and a client on a fast clock refuses any peer but the emulator (a real
robot's cycle runs on the wall clock).
"""

from __future__ import annotations

import math
import os
import select
import time
from collections.abc import Sequence
from typing import Any

from ..errors import RobotLinkError

RATE_VARIABLE = "AFVSC_CLOCK_RATE"
EMULATOR_NAME = "afvsc-emulator"  # the SYNC2 name the emulator reports


class Clock:
    """Seconds of this clock = `rate` x wall-clock seconds (rate 1: the wall clock)."""

    def __init__(self, rate: float = 1.0) -> None:
        self.rate = 1.0
        self._origin = time.monotonic()
        self.set_rate(rate)

    def set_rate(self, rate: float) -> None:
        if not 0 < rate < 1000:
            raise RobotLinkError(f"{RATE_VARIABLE}={rate!r}: expected a number in (0, 1000)")
        self.rate, self._origin = rate, time.monotonic()

    def monotonic(self) -> float:
        """Now, on this clock (a monotonic time, like time.monotonic())."""
        wall = time.monotonic()
        return wall if self.rate == 1.0 else self._origin + (wall - self._origin) * self.rate

    def sleep(self, seconds: float) -> None:
        time.sleep(max(0.0, seconds) / self.rate)

    def select(self, fds: Sequence[Any], timeout: float) -> list[Any]:
        """The fds ready to read within `timeout` seconds of this clock."""
        ready, _, _ = select.select(fds, [], [], max(0.0, timeout) / self.rate)
        return ready

    def check_peer(self, name: str) -> None:
        """On a fast clock only the emulator may be driven: its cycle runs on this clock."""
        if self.rate != 1.0 and name != EMULATOR_NAME:
            raise RobotLinkError(
                f"{RATE_VARIABLE}={self.rate:g}: the peer {name!r} is not the emulator; "
                "a robot runs on the wall clock (unset the variable)"
            )


def rate_from_environment() -> float:
    """The rate `AFVSC_CLOCK_RATE` asks for (1 when it is unset)."""
    text = os.environ.get(RATE_VARIABLE, "").strip()
    try:
        rate = float(text) if text else 1.0
    except ValueError:
        rate = math.nan
    if not 0 < rate < 1000:
        raise RobotLinkError(f"{RATE_VARIABLE}={text!r}: expected a number in (0, 1000), e.g. 5")
    return rate


CLOCK = Clock()  # the robot code's clock; the CLI sets its rate from the environment
