"""The robot's own alarms in a SIP (docs/protocol.md section 7), pure.

Field 9 (flags): bit 0 motors enabled, bit 5 e-stop pressed or not relieved. Field 7
(stall and bumpers): bit 0 left and bit 8 right motor stall, bits 1-7 rear and 9-15 front
bump switches. `run_robot.stop_on_alarms` names the ones that end a run and
`run_robot.alarm_sips` how many SIPs in a row must show one (docs/robot.md).
"""

from __future__ import annotations

from collections.abc import Iterable

from .protocol.sip import Sip

# name -> bit of the `alarms` column
ALARM_BITS = {"motors_off": 1, "estop": 2, "stall": 4, "bumper": 8}
ALARM_WORDS = {
    "motors_off": "motors off",
    "estop": "e-stop",
    "stall": "motor stall",
    "bumper": "bumper pressed",
}
STALL_BITS = 0x0101
BUMPER_BITS = 0xFEFE
ESTOP_BIT = 0x20


def alarm_mask(sip: Sip) -> int:
    """The alarms a SIP shows, as ALARM_BITS summed."""
    mask = 0 if sip.flags & 1 else ALARM_BITS["motors_off"]
    if sip.flags & ESTOP_BIT:
        mask |= ALARM_BITS["estop"]
    if sip.stall & STALL_BITS:
        mask |= ALARM_BITS["stall"]
    if sip.stall & BUMPER_BITS:
        mask |= ALARM_BITS["bumper"]
    return mask


def alarm_names(mask: int) -> list[str]:
    return [name for name, bit in ALARM_BITS.items() if mask & bit]


class AlarmRule:
    """Ends a run when `sips` SIPs in a row show one of the alarms in `names`."""

    def __init__(self, names: Iterable[str], sips: int) -> None:
        self.mask = sum(ALARM_BITS[n] for n in set(names))
        self.sips = sips
        self._run = 0

    def check(self, sip: Sip, t: float) -> str | None:
        """None, or why the run must end."""
        active = alarm_mask(sip) & self.mask
        self._run = self._run + 1 if active else 0
        if not active or self._run < self.sips:
            return None
        words = ", ".join(ALARM_WORDS[n] for n in alarm_names(active))
        return (f"t={t:.2f} s: the robot reports {words} (SIP flags 0x{sip.flags:04X}, stall "
                f"and bumpers 0x{sip.stall:04X}) in {self._run} SIPs in a row")  # fmt: skip
