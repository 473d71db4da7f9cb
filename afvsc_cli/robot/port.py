"""The byte link to a robot: ports opened with pyserial's serial_for_url, packets read with
timeouts through the streaming parser.

`--port` accepts a device path (/dev/ttyS0, /dev/pts/3), `tcp://HOST:PORT` (mapped to
pyserial's `socket://`, for MobileSim/AMRISim and the emulator), or any pyserial URL
(`socket://`, `loop://`, `spy://...` to dump the traffic).
"""

from __future__ import annotations

import contextlib
import re
from collections import deque
from typing import Any

import serial

from ..errors import RobotLinkError
from .clock import CLOCK
from .protocol.codec import Packet
from .protocol.parser import PacketParser

_TCP = re.compile(r"^tcp://(?P<host>[^:/]+):(?P<port>\d+)/?$")
WRITE_TIMEOUT = 1.0  # s: a peer that stops reading is a lost link
POLL = 0.002  # s: sleep between polls of ports without a file descriptor
READ_CHUNK = 4096  # bytes per read: the parser holds at most one packet more
MAX_QUEUE = 256  # packets parsed but not yet taken; beyond it the oldest are dropped


def port_url(port: str) -> str:
    """The pyserial URL of a --port value: tcp://HOST:PORT becomes socket://HOST:PORT."""
    if port.startswith("tcp://"):
        m = _TCP.match(port)
        if not m or not 0 < int(m["port"]) < 65536:
            raise RobotLinkError(f"{port}: expected tcp://HOST:PORT, e.g. tcp://127.0.0.1:8101")
        return f"socket://{m['host']}:{m['port']}"
    return port


def open_port(port: str, baud: int) -> Any:
    """Open --port; a device is locked for exclusive use. RobotLinkError with the reason."""
    url = port_url(port)
    device = "://" not in url
    try:
        return serial.serial_for_url(
            url,
            baudrate=baud,
            timeout=0,  # non-blocking reads; Link waits with select
            write_timeout=WRITE_TIMEOUT,
            **({"exclusive": True} if device else {}),
        )
    except (serial.SerialException, OSError, ValueError) as exc:
        raise RobotLinkError(f"{port}: cannot open: {_reason(exc)}") from None


def _reason(exc: BaseException) -> str:
    text = str(exc)
    if "returned no data" in text or "disconnected" in text:  # pyserial's words for EOF
        return "the device or connection has gone (unplugged, closed or the peer exited)"
    if "exclusively lock" in text or "Resource temporarily unavailable" in text:
        return "port busy (another program has it open)"
    errnos = re.findall(r"\[Errno \d+\] ([^:\]]+)", text)
    if errnos:  # pyserial nests the OS error in its own text: the last one is the cause
        return str(errnos[-1]).strip().lower()
    return text or type(exc).__name__


class Link:
    """Packets over an open pyserial port: `send(bytes)`, `receive(timeout)`.

    Every read or write failure (unplugged adapter, closed socket, vanished pty) becomes a
    RobotLinkError. The two directions fail on their own: after a failed read, receive
    refuses (`read_failed`) but send still tries, since a robot that can no longer be heard
    may still hear a STOP. Memory stays bounded whatever the peer sends: reads of
    READ_CHUNK bytes, at most MAX_QUEUE packets waiting (`packets_dropped` counts the rest).
    """

    def __init__(self, port: Any, name: str = "") -> None:
        self.port = port
        self.name = name or str(getattr(port, "port", "") or "robot")
        self.parser = PacketParser()
        self._queue: deque[tuple[Packet, float]] = deque()
        self.read_failed = False
        self.write_failed = False
        self.last_write = 0.0
        self.bytes_in = 0
        self.recording: list[bytes] | None = None  # a list: every write is kept in it
        self.packets_dropped = 0
        try:
            self._fd: int | None = port.fileno()
        except Exception:  # loop:// and other ports without a descriptor
            self._fd = None

    @property
    def lost(self) -> bool:
        """Either direction has failed."""
        return self.read_failed or self.write_failed

    def send(self, data: bytes) -> None:
        """Write data; tried even after an earlier failure (the caller decides to go on)."""
        try:
            self.port.write(data)
        except (serial.SerialException, OSError) as exc:
            self.write_failed = True
            raise RobotLinkError(f"{self.name}: link lost while writing: {_reason(exc)}") from None
        self.last_write = CLOCK.monotonic()
        if self.recording is not None:
            self.recording.append(data)

    def receive(self, timeout: float) -> tuple[Packet, float] | None:
        """The next packet and the monotonic time its last bytes were read, or None."""
        deadline = CLOCK.monotonic() + timeout
        while not self._queue:
            self._read()
            if self._queue:
                break
            left = deadline - CLOCK.monotonic()
            if left <= 0:
                return None
            self._wait(left)
        return self._queue.popleft()

    def drain(self, duration: float) -> int:
        """Read and drop whatever arrives for `duration` seconds; the number of packets."""
        n, deadline = 0, CLOCK.monotonic() + duration
        while (left := deadline - CLOCK.monotonic()) > 0:
            n += self.receive(left) is not None
        return n

    def _wait(self, timeout: float) -> None:
        if self._fd is None:
            CLOCK.sleep(min(timeout, POLL))
            return
        try:
            CLOCK.select([self._fd], timeout)
        except (OSError, ValueError):
            CLOCK.sleep(min(timeout, POLL))

    def _read(self) -> None:
        if self.read_failed:
            raise RobotLinkError(f"{self.name}: link lost")
        try:
            data = self.port.read(READ_CHUNK)
        except (serial.SerialException, OSError) as exc:
            self.read_failed = True
            raise RobotLinkError(f"{self.name}: link lost: {_reason(exc)}") from None
        if data:
            now = CLOCK.monotonic()
            self.bytes_in += len(data)
            self._queue.extend((p, now) for p in self.parser.feed(data))
            while len(self._queue) > MAX_QUEUE:
                self._queue.popleft()
                self.packets_dropped += 1

    def close(self) -> None:
        with contextlib.suppress(Exception):  # a port already gone must not hide the real error
            self.port.close()
