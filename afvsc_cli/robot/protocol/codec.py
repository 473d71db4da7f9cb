"""Packet framing, checksum and command encoding (docs/protocol.md sections 2-4, 6).

A packet is `FA FB count id data[N] chk_hi chk_lo` with count = N + 3; data fields are
little-endian, the checksum big-endian. Command integer arguments are a type byte (0x3B
positive, 0x1B negative) and the 16-bit little-endian magnitude: never two's complement.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from ...errors import ProtocolError

HEADER = b"\xfa\xfb"
MIN_COUNT = 3  # id + two checksum bytes
MAX_COUNT = 249  # u8 count; ARIA's own packets stay under ~205 bytes
ARG_INT = 0x3B
ARG_NEG_INT = 0x1B
ARG_STR = 0x2B
INT_LIMIT = 32767  # ARIA's argument is a C short; -32767 ... 32767
VEL2_LIMIT = 127  # per wheel, in Vel2Divisor units (+128 would wrap to -128)


class Cmd(IntEnum):
    """Client-to-robot command numbers used here (AriaCoda ArCommands.h)."""

    PULSE = 0  # also SYNC0
    OPEN = 1  # also SYNC1
    CLOSE = 2  # also SYNC2
    ENABLE = 4
    SETA = 5
    SETV = 6
    SETO = 7
    MOVE = 8
    ROTATE = 9
    SETRV = 10
    VEL = 11
    HEAD = 12
    DHEAD = 13
    CONFIG = 18
    ENCODER = 19
    SETRVDIR = 20
    RVEL = 21
    SETRA = 23
    SONAR = 28
    STOP = 29
    VEL2 = 32
    IOREQUEST = 40
    BUMPSTALL = 44
    HOSTBAUD = 50
    ESTOP = 55
    BATTERYINFO = 62  # "exit" in old simulators: AMRISim ignores it, and so does the emulator


# Robot-to-client packet types.
SYNC0, SYNC1, SYNC2 = 0, 1, 2
CONFIG_PACKET = 0x20
SIP_IDS = (0x32, 0x33)


@dataclass(frozen=True)
class Packet:
    """One framed packet: its id (command number or packet type) and its data bytes."""

    id: int
    data: bytes = b""

    def encode(self) -> bytes:
        return frame(self.id, self.data)


def checksum(body: bytes) -> int:
    """Sum of big-endian byte pairs mod 2^16; an odd last byte is XORed in (section 2.1)."""
    c, n = 0, len(body)
    for i in range(0, n - 1, 2):
        c = (c + (body[i] << 8 | body[i + 1])) & 0xFFFF
    if n % 2:
        c ^= body[-1]
    return c


def frame(packet_id: int, data: bytes = b"") -> bytes:
    """The complete packet for an id and its data bytes."""
    if not 0 <= packet_id <= 0xFF:
        raise ProtocolError(f"packet id {packet_id} is not a byte")
    count = len(data) + MIN_COUNT
    if count > MAX_COUNT:
        raise ProtocolError(
            f"packet id {packet_id}: {len(data)} data bytes, at most {MAX_COUNT - 3}"
        )
    body = bytes((packet_id,)) + data
    return HEADER + bytes((count,)) + body + checksum(body).to_bytes(2, "big")


def int_arg(value: int) -> bytes:
    """A signed integer argument: type byte then the little-endian magnitude."""
    if not -INT_LIMIT <= value <= INT_LIMIT:
        raise ProtocolError(f"integer argument {value} outside -{INT_LIMIT}..{INT_LIMIT}")
    kind = ARG_INT if value >= 0 else ARG_NEG_INT
    return bytes((kind,)) + abs(value).to_bytes(2, "little")


def str_arg(text: str) -> bytes:
    """A string argument as ARIA's comStr sends it: 0x2B, length, characters, one NUL."""
    raw = text.encode("ascii")
    if len(raw) > 199:
        raise ProtocolError(f"string argument of {len(raw)} characters, at most 199")
    return bytes((ARG_STR, len(raw))) + raw + b"\x00"


def command(cmd: int, arg: int | None = None) -> bytes:
    """A command packet with no argument or one integer argument."""
    return frame(int(cmd), b"" if arg is None else int_arg(arg))


def sync(n: int) -> bytes:
    """SYNC0, SYNC1 or SYNC2: the bare packet with id n (section 5.1)."""
    if n not in (SYNC0, SYNC1, SYNC2):
        raise ProtocolError(f"no SYNC{n}")
    return frame(n)


def pulse() -> bytes:
    return command(Cmd.PULSE)


def open_() -> bytes:
    return command(Cmd.OPEN, 1)  # ARIA sends OPEN with int 1


def close() -> bytes:
    return command(Cmd.CLOSE, 1)


def enable(on: bool) -> bytes:
    return command(Cmd.ENABLE, 1 if on else 0)


def seto() -> bytes:
    return command(Cmd.SETO)


def vel(mm_s: int) -> bytes:
    """Translational velocity, mm/s."""
    return command(Cmd.VEL, mm_s)


def rvel(deg_s: int) -> bytes:
    """Rotational velocity, deg/s, positive counter-clockwise."""
    return command(Cmd.RVEL, deg_s)


def seta(mm_s2: int) -> bytes:
    """Translational acceleration (> 0) or deceleration (< 0), mm/s^2."""
    return command(Cmd.SETA, mm_s2)


def setra(deg_s2: int) -> bytes:
    """Rotational acceleration (> 0) or deceleration (< 0), deg/s^2."""
    return command(Cmd.SETRA, deg_s2)


def setv(mm_s: int) -> bytes:
    return command(Cmd.SETV, mm_s)


def setrv(deg_s: int) -> bytes:
    return command(Cmd.SETRV, deg_s)


def stop() -> bytes:
    return command(Cmd.STOP)


def estop() -> bytes:
    return command(Cmd.ESTOP, 1)  # ARIA sends it with int 1


def config_request() -> bytes:
    return command(Cmd.CONFIG, 1)


def vel2_value(left: int, right: int) -> int:
    """VEL2's 16-bit value: high byte the left wheel, low byte the right, each an i8."""
    for side, v in (("left", left), ("right", right)):
        if not -VEL2_LIMIT <= v <= VEL2_LIMIT:
            raise ProtocolError(f"VEL2 {side} wheel {v} outside -{VEL2_LIMIT}..{VEL2_LIMIT}")
    raw = ((left & 0xFF) << 8) | (right & 0xFF)
    return raw - 0x10000 if raw & 0x8000 else raw


def vel2(left: int, right: int) -> bytes:
    """Independent wheel velocities in Vel2Divisor units (section 6)."""
    return command(Cmd.VEL2, vel2_value(left, right))


def split_vel2(value: int) -> tuple[int, int]:
    """(left, right) wheel units from VEL2's signed 16-bit value."""
    raw = value & 0xFFFF
    left, right = raw >> 8, raw & 0xFF
    return left - 256 if left > 127 else left, right - 256 if right > 127 else right


def read_int_arg(data: bytes) -> int:
    """The robot's reading of an integer argument: missing bytes read as 0 (section 3)."""
    padded = data[:3].ljust(3, b"\x00")
    value = int.from_bytes(padded[1:3], "little")
    return -value if padded[0] == ARG_NEG_INT else value


def read_str_arg(data: bytes) -> str:
    """The robot's reading of a string argument: the length byte, stopping early at a NUL."""
    if len(data) < 2 or data[0] != ARG_STR:
        return ""
    raw = data[2 : 2 + data[1]].split(b"\x00", 1)[0]
    return raw.decode("ascii", errors="replace")


def describe_command(packet: Packet) -> str:
    """A one-line readable form of a client command, e.g. `VEL 300` or `VEL2 -5 10`."""
    try:
        name = Cmd(packet.id).name
    except ValueError:
        name = f"CMD{packet.id}"
    if not packet.data:
        return name
    if packet.id == Cmd.VEL2:
        left, right = split_vel2(read_int_arg(packet.data))
        return f"{name} {left} {right}"
    if packet.data[0] == ARG_STR:
        return f"{name} {read_str_arg(packet.data)!r}"
    return f"{name} {read_int_arg(packet.data)}"
