"""The client side of a robot session: sync handshake, OPEN and setup, and the safe stop.

Sequence as ARIA's (docs/protocol.md section 5): SYNC0/1/2 with retries, the identity
strings of the SYNC2 reply, OPEN, CONFIG, then SETO, ENABLE 1 and SETA/SETRA from the
configuration. Every way out sends STOP, waits for the robot to come to rest, ENABLE 0, CLOSE.
HOSTBAUD switching (section 5.3) is not done: the link stays at its opening baud rate.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

from ..config import RunRobot
from ..errors import ProtocolError, RobotLinkError
from .port import Link
from .protocol import codec
from .protocol.codec import CONFIG_PACKET, SIP_IDS
from .protocol.sip import ModelFactors, decode_config, decode_sip, split_strings
from .protocol.sip_odometry import velocities

SIMULATOR_NAMES = ("amrisim", "mobilesim", "afvsc-emulator")
ROBOT_CLASS = "pioneer"
CONFIG_WAIT = 1.0  # s, as ARIA (request repeated every 200 ms)
STANDSTILL_WAIT = 2.0  # s: longest wait for the robot to stop before ENABLE 0
STANDSTILL_V = 0.01  # m/s
STANDSTILL_OMEGA = 0.02  # rad/s


@dataclass(frozen=True)
class Peer:
    """What the robot says it is (SYNC2 reply) and its CONFIG packet if it sent one."""

    name: str
    robot_class: str
    subclass: str
    config: dict[str, int | str] = field(default_factory=dict)

    @property
    def serial(self) -> str:
        return str(self.config.get("serial", ""))

    @property
    def is_simulator(self) -> bool:
        """AMRISim/MobileSim name themselves in SYNC2 and send serial `SIM` in CONFIG."""
        return self.name.lower() in SIMULATOR_NAMES or self.serial == "SIM"

    @property
    def sip_cycle(self) -> float | None:
        ms = self.config.get("sip_cycle", 0)
        return ms / 1000.0 if isinstance(ms, int) and ms > 0 else None

    def as_dict(self) -> dict[str, Any]:
        keys = ("serial", "firmware_version", "sip_cycle", "watchdog")
        extra = {k: self.config[k] for k in keys if k in self.config}
        return {"name": self.name, "class": self.robot_class, "subclass": self.subclass, **extra}


def handshake(link: Link, timeout: float, attempts: int) -> Peer:
    """SYNC0, SYNC1, SYNC2 until the robot answers all three in order; its identity."""
    link.drain(0.2)  # whatever was in the line before we spoke
    state, misses, sent = 0, 0, 0
    while misses < attempts and sent < 10 * attempts:
        link.send(codec.sync(state))
        sent += 1
        got = link.receive(timeout)
        if got is None:
            misses, state = misses + 1, 0
            continue
        packet = got[0]
        if packet.id == state == codec.SYNC2:
            return _identity(link, packet.data)
        if packet.id == state:
            state += 1
        elif packet.id in SIP_IDS:  # still open from an earlier session: close it, start over
            link.send(codec.close())
            link.drain(0.2)
            state = 0
        else:
            link.drain(0.1)
            state = 0
    raise RobotLinkError(_no_sync(link, sent))


def _no_sync(link: Link, sent: int) -> str:
    p = link.parser
    if link.bytes_in and not p.packets:
        return (
            f"{link.name}: the peer answers but not in the ARCOS protocol ({link.bytes_in} bytes,"
            f" no valid packet, {p.checksum_errors} checksum errors): is it a Pioneer-family robot?"
        )
    if not link.bytes_in:
        return (
            f"{link.name}: no answer to sync after {sent} tries (is the robot on and free, the port and"
            " the baud rate right?)"
        )
    return f"{link.name}: the peer did not complete the sync handshake after {sent} tries"


def _identity(link: Link, data: bytes) -> Peer:
    try:
        name, robot_class, subclass = split_strings(data, 3)
    except ProtocolError as exc:
        raise RobotLinkError(f"{link.name}: bad SYNC2 reply ({exc}): not a Pioneer?") from None
    peer = Peer(name, robot_class, subclass)
    if robot_class.lower() != ROBOT_CLASS:
        _send_quietly(link, codec.close())
        raise RobotLinkError(
            f"{link.name}: the peer is a {robot_class!r} robot ({name}, {subclass}), not a Pioneer"
        )
    return peer


def open_session(link: Link, peer: Peer) -> Peer:
    """OPEN (SIPs begin), then CONFIG: the peer with its CONFIG values if it sent them."""
    time.sleep(0.1)  # ARIA waits one cycle after the handshake
    link.send(codec.open_())
    deadline, next_request = time.monotonic() + CONFIG_WAIT, 0.0
    while (now := time.monotonic()) < deadline:
        if now >= next_request:
            link.send(codec.config_request())
            next_request = now + 0.2
        got = link.receive(min(0.05, deadline - now))
        if got is not None and got[0].id == CONFIG_PACKET:
            return Peer(peer.name, peer.robot_class, peer.subclass, decode_config(got[0].data))
    return peer


def prepare_motion(link: Link, settings: RunRobot, dry_run: bool) -> None:
    """Reset odometry; unless dry-running, enable the motors and set the ramp limits."""
    link.send(codec.seto())
    if dry_run:
        return
    link.send(codec.enable(True))
    link.send(codec.seta(round(1000.0 * settings.trans_accel)))
    link.send(codec.seta(-round(1000.0 * settings.trans_decel)))
    link.send(codec.setra(round(math.degrees(settings.rot_accel))))
    link.send(codec.setra(-round(math.degrees(settings.rot_decel))))


def _send_quietly(link: Link, data: bytes) -> bool:
    try:
        link.send(data)
        return True
    except RobotLinkError:
        return False


def safe_stop(link: Link, factors: ModelFactors, wait: bool = True) -> str | None:
    """STOP, wait (at most STANDSTILL_WAIT) for the SIPs to show rest, ENABLE 0, CLOSE.

    Never raises; returns a note if the robot could not be reached.
    """
    if not _send_quietly(link, codec.stop()):
        return "the robot could not be reached to stop it"
    deadline = time.monotonic() + (STANDSTILL_WAIT if wait else 0.0)
    while (left := deadline - time.monotonic()) > 0:
        try:
            got = link.receive(left)
        except RobotLinkError:
            break
        if got is None or got[0].id not in SIP_IDS:
            continue
        try:
            v, w = velocities(decode_sip(got[0].data), factors)
        except ProtocolError:
            continue
        if abs(v) < STANDSTILL_V and abs(w) < STANDSTILL_OMEGA:
            break
    ok = _send_quietly(link, codec.enable(False))
    time.sleep(0.1)  # ARIA waits 100 ms between ENABLE 0 and CLOSE
    ok = _send_quietly(link, codec.close()) and ok
    return None if ok else "STOP was sent but ENABLE 0 / CLOSE could not be"
