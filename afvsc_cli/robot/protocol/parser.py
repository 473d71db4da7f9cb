"""A streaming packet parser: feed it bytes as they arrive, get the complete packets back.

It hunts for the `FA FB` header, checks the count and the checksum, and on any failure drops
one byte and hunts again, so garbage never hides a real packet for long (pitfall 1 of
docs/protocol.md section 11). While a candidate packet is still incomplete, a complete valid
packet starting later in the buffer wins: the incomplete candidate was a false header.
"""

from __future__ import annotations

from .codec import HEADER, MAX_COUNT, MIN_COUNT, Packet, checksum


class PacketParser:
    """Incremental framing: `feed(bytes) -> list[Packet]`; never raises on any input.

    Counters: `packets` (valid packets returned), `checksum_errors` (complete candidates
    whose checksum failed), `bad_counts` (headers with an impossible count byte) and
    `discarded` (bytes dropped while hunting for a header).
    """

    def __init__(self, max_count: int = MAX_COUNT) -> None:
        self.max_count = max_count
        self._buf = bytearray()
        self.packets = 0
        self.checksum_errors = 0
        self.bad_counts = 0
        self.discarded = 0

    @property
    def pending(self) -> int:
        """Bytes held back, waiting for the rest of a packet."""
        return len(self._buf)

    def feed(self, data: bytes) -> list[Packet]:
        self._buf += data
        out: list[Packet] = []
        while True:
            packet = self._next()
            if packet is None:
                return out
            out.append(packet)

    def _drop(self, n: int) -> None:
        self.discarded += n
        del self._buf[:n]

    def _valid_at(self, i: int) -> int:
        """Length of a complete valid packet at buf[i], else 0 (no counters touched)."""
        buf = self._buf
        if len(buf) < i + 3 or buf[i : i + 2] != HEADER:
            return 0
        count = buf[i + 2]
        end = i + 3 + count
        if count < MIN_COUNT or count > self.max_count or len(buf) < end:
            return 0
        return end - i if checksum(bytes(buf[i + 3 : end - 2])) == _word(buf, end - 2) else 0

    def _next(self) -> Packet | None:
        buf = self._buf
        while True:
            start = buf.find(HEADER)
            if start < 0:  # keep a trailing FA: it may be the first half of a header
                self._drop(len(buf) - 1 if buf.endswith(HEADER[:1]) else len(buf))
                return None
            if start:
                self._drop(start)
            if len(buf) < 3:
                return None
            count = buf[2]
            if count < MIN_COUNT or count > self.max_count:
                self.bad_counts += 1
                self._drop(1)
                continue
            end = 3 + count
            if len(buf) < end:  # incomplete: unless a later packet proves it false
                later = self._later_packet()
                if later is None:
                    return None
                self._drop(later)
                continue
            if checksum(bytes(buf[3 : end - 2])) != _word(buf, end - 2):
                self.checksum_errors += 1
                self._drop(1)
                continue
            packet = Packet(buf[3], bytes(buf[4 : end - 2]))
            del buf[:end]
            self.packets += 1
            return packet

    def _later_packet(self) -> int | None:
        """Offset of the first complete valid packet after the header at 0, if any."""
        i = self._buf.find(HEADER, 1)
        while i > 0:
            if self._valid_at(i):
                return i
            i = self._buf.find(HEADER, i + 1)
        return None


def _word(buf: bytearray, i: int) -> int:
    return buf[i] << 8 | buf[i + 1]
