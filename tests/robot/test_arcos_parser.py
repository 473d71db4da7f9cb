"""The streaming parser: split packets, junk, bad checksums, and hypothesis properties."""

from hypothesis import given, settings
from hypothesis import strategies as st

from afvsc_cli.robot.protocol import codec
from afvsc_cli.robot.protocol.codec import Packet, frame
from afvsc_cli.robot.protocol.parser import PacketParser

VEL = codec.vel(300)
SIP_LIKE = frame(0x32, bytes(range(30)))


def test_packets_split_at_every_byte_boundary():
    stream = VEL + SIP_LIKE + codec.stop()
    for cut in range(len(stream) + 1):
        p = PacketParser()
        got = p.feed(stream[:cut]) + p.feed(stream[cut:])
        assert [g.id for g in got] == [0x0B, 0x32, 0x1D], cut
        assert p.pending == 0 and p.checksum_errors == 0


def test_byte_by_byte_feed():
    p = PacketParser()
    got = [pkt for b in SIP_LIKE + VEL for pkt in p.feed(bytes((b,)))]
    assert [g.encode() for g in got] == [SIP_LIKE, VEL]


def test_junk_between_packets_is_skipped_and_counted():
    p = PacketParser()
    got = p.feed(b"WMS2\r" + VEL + b"\xfa\x00\xfb\xfa" + VEL + b"\xfa")
    assert [g.encode() for g in got] == [VEL, VEL]
    assert p.discarded >= 9 and p.pending == 1  # the trailing FA may start a header


def test_bad_checksum_is_counted_and_the_next_packet_found():
    bad = bytearray(VEL)
    bad[-1] ^= 0x01
    p = PacketParser()
    got = p.feed(bytes(bad) + codec.stop())
    assert [g.id for g in got] == [0x1D]
    assert p.checksum_errors == 1 and p.packets == 1


def test_impossible_count_is_skipped():
    p = PacketParser()
    assert [g.id for g in p.feed(b"\xfa\xfb\x02" + VEL)] == [0x0B]
    assert p.bad_counts == 1


def test_false_header_with_a_long_count_does_not_hold_back_a_real_packet():
    p = PacketParser()
    got = p.feed(b"\xfa\xfb\xc8\x00\x01" + VEL)  # claims 200 bytes, only VEL follows
    assert [g.encode() for g in got] == [VEL]


packets = st.builds(
    Packet,
    st.integers(0, 255),
    st.binary(max_size=60),
)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=2000), st.lists(st.integers(1, 64), max_size=50))
def test_parser_never_raises_on_arbitrary_bytes(data, cuts):
    p = PacketParser()
    pos, out = 0, []
    for c in cuts:
        out += p.feed(data[pos : pos + c])
        pos += c
    out += p.feed(data[pos:])
    assert all(isinstance(x, Packet) for x in out)
    assert p.packets == len(out) and p.pending <= len(data)
    assert all(frame(x.id, x.data) in data for x in out)


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.tuples(st.binary(max_size=40), packets), min_size=1, max_size=12),
    st.binary(max_size=40),
    st.integers(1, 97),
)
def test_parser_finds_every_packet_embedded_in_noise(chunks, tail, step):
    stream = b"".join(noise + pkt.encode() for noise, pkt in chunks) + tail
    p = PacketParser()
    got = []
    for i in range(0, len(stream), step):
        got += p.feed(stream[i : i + step])
    wanted = [pkt for _, pkt in chunks]
    it = iter(got)  # every embedded packet, in order (noise may add packets of its own)
    assert all(any(g == w for g in it) for w in wanted), (wanted, got)
