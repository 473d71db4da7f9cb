"""Known-answer packets (docs/protocol.md section 2 and 7.3), round trips, wrap-around."""

import math

import pytest

from afvsc_cli.errors import ProtocolError
from afvsc_cli.robot.protocol import codec
from afvsc_cli.robot.protocol.codec import Cmd, Packet, checksum, frame
from afvsc_cli.robot.protocol.parser import PacketParser
from afvsc_cli.robot.protocol.sip import (
    MODELS,
    Sip,
    decode_config,
    decode_sip,
    encode_config,
    encode_sip,
    identity_data,
    model_factors,
    sip_from_motion,
    split_strings,
)
from afvsc_cli.robot.protocol.sip_odometry import (
    SipOdometry,
    heading_delta,
    position_delta,
    velocities,
)


def h(text: str) -> bytes:
    return bytes.fromhex(text)


KNOWN = [
    (codec.sync(0), "FA FB 03 00 00 00"),
    (codec.pulse(), "FA FB 03 00 00 00"),
    (codec.sync(1), "FA FB 03 01 00 01"),
    (codec.sync(2), "FA FB 03 02 00 02"),
    (codec.vel(300), "FA FB 06 0B 3B 2C 01 37 3C"),
    (codec.vel(-300), "FA FB 06 0B 1B 2C 01 37 1C"),
    (codec.rvel(20), "FA FB 06 15 3B 14 00 29 3B"),
    (codec.rvel(-20), "FA FB 06 15 1B 14 00 29 1B"),
    (codec.open_(), "FA FB 06 01 3B 01 00 02 3B"),
    (codec.close(), "FA FB 06 02 3B 01 00 03 3B"),
    (codec.enable(True), "FA FB 06 04 3B 01 00 05 3B"),
    (codec.enable(False), "FA FB 06 04 3B 00 00 04 3B"),
    (codec.config_request(), "FA FB 06 12 3B 01 00 13 3B"),
    (codec.command(237, 1), "FA FB 06 ED 3B 01 00 EE 3B"),  # SIM_STAT 1
    (codec.setv(1000), "FA FB 06 06 3B E8 03 EE 3E"),
    (codec.seta(-500), "FA FB 06 05 1B F4 01 F9 1C"),
    (codec.stop(), "FA FB 03 1D 00 1D"),
    (codec.estop(), "FA FB 06 37 3B 01 00 38 3B"),
    (codec.vel2(5, 10), "FA FB 06 20 3B 0A 05 2A 40"),
    (codec.vel2(-5, 10), "FA FB 06 20 1B F6 04 16 1F"),
    (frame(15, codec.str_arg("abc")), "FA FB 09 0F 2B 03 61 62 63 00 74 EF"),
    (
        frame(0xE0, h("00 E8 03 00 00 0C FE FF FF 5A 00 00 00")),  # SIM_SET_POSE
        "FA FB 10 E0 00 E8 03 00 00 0C FE FF FF 5A 00 00 00 2F 00",
    ),
    (
        frame(2, identity_data("AMRISim", "Pioneer", "powerbot")),
        "FA FB 1C 02 41 4D 52 49 53 69 6D 00 50 69 6F 6E 65 65 72 00 70 6F 77 65 72 62 6F 74 00 EB B1",
    ),
]  # fmt: skip

WORKED_SIP = h(
    "FA FB 26 32 B8 06 A4 FC FF 03 FA 00 5E 01 F0 00 00 00 00 1F 00 00 00 00 00 00 FF FF"
    " F0 00 00 6B 00 00 00 00 00 81 00 48 92"
)


@pytest.mark.parametrize(("packet", "expected"), KNOWN)
def test_known_answer_packets(packet, expected):
    assert packet == h(expected)
    (parsed,) = PacketParser().feed(packet)
    assert parsed.encode() == packet


def test_checksum_odd_length_xors_the_last_byte():
    assert checksum(b"\x1d") == 0x1D
    assert checksum(b"\x0b\x3b\x2c\x01") == 0x373C
    assert checksum(b"\x01\x02\x03") == 0x0102 ^ 0x03


@pytest.mark.parametrize("value", [0, 1, -1, 255, 256, -256, 32767, -32767, 12345, -4321])
def test_int_argument_round_trip_and_sign_magnitude(value):
    arg = codec.int_arg(value)
    assert arg[0] == (0x3B if value >= 0 else 0x1B)
    assert int.from_bytes(arg[1:], "little") == abs(value)  # magnitude, not two's complement
    assert codec.read_int_arg(arg) == value


def test_out_of_range_arguments_are_refused():
    for bad in (32768, -32768, 100000):
        with pytest.raises(ProtocolError, match="outside"):
            codec.int_arg(bad)
    with pytest.raises(ProtocolError, match="VEL2 left"):
        codec.vel2(128, 0)
    with pytest.raises(ProtocolError, match="at most"):
        frame(1, bytes(300))


def test_missing_argument_reads_as_zero():
    assert codec.read_int_arg(b"") == 0
    assert codec.read_int_arg(b"\x3b\x05") == 5


COMMANDS = [
    (codec.pulse(), Cmd.PULSE, None),
    (codec.open_(), Cmd.OPEN, 1),
    (codec.close(), Cmd.CLOSE, 1),
    (codec.enable(True), Cmd.ENABLE, 1),
    (codec.enable(False), Cmd.ENABLE, 0),
    (codec.seto(), Cmd.SETO, None),
    (codec.vel(-1234), Cmd.VEL, -1234),
    (codec.rvel(-45), Cmd.RVEL, -45),
    (codec.seta(800), Cmd.SETA, 800),
    (codec.setra(-90), Cmd.SETRA, -90),
    (codec.setv(600), Cmd.SETV, 600),
    (codec.setrv(-60), Cmd.SETRV, -60),
    (codec.stop(), Cmd.STOP, None),
    (codec.estop(), Cmd.ESTOP, 1),
    (codec.config_request(), Cmd.CONFIG, 1),
]


@pytest.mark.parametrize(("packet", "cmd", "arg"), COMMANDS)
def test_every_command_round_trips(packet, cmd, arg):
    (p,) = PacketParser().feed(packet)
    assert p.id == cmd
    assert (codec.read_int_arg(p.data) if p.data else None) == arg
    text = cmd.name if arg is None else f"{cmd.name} {arg}"
    assert codec.describe_command(p) == text


@pytest.mark.parametrize(
    ("left", "right"), [(5, 10), (-5, 10), (5, -10), (-127, -127), (127, 127), (0, -1)]
)
def test_vel2_round_trip(left, right):
    (p,) = PacketParser().feed(codec.vel2(left, right))
    assert codec.split_vel2(codec.read_int_arg(p.data)) == (left, right)
    assert codec.describe_command(p) == f"VEL2 {left} {right}"


def test_worked_sip_decodes_as_the_reference_says():
    (p,) = PacketParser().feed(WORKED_SIP)
    assert p.id == 0x32
    sip = decode_sip(p.data)
    f = model_factors("powerbot")
    assert (sip.x, sip.y & 0x7FFF, sip.th) == (1720, 31908, 1023)
    assert sip.x * f.dist_conv == pytest.approx(999.8, abs=0.05)
    assert (sip.left, sip.right, sip.battery, sip.flags) == (250, 350, 240, 0x1F)
    assert sip.motors_enabled and not sip.stalled
    assert (sip.digital_in, sip.digital_out, sip.battery_x10, sip.rot_vel) == (255, 255, 240, 107)
    assert (sip.temperature, sip.state_of_charge, sip.controller_time) == (-127, 0, None)
    v, w = velocities(sip, f)
    assert v == pytest.approx(0.3) and math.degrees(w) == pytest.approx(10.7)
    assert frame(*encode_sip(sip)) == WORKED_SIP  # and back, byte for byte


def test_sip_without_optional_fields_uses_the_wheels_for_omega():
    sip = Sip(x=1, y=2, th=-3, left=250, right=350, sonars=((0, 1500), (7, 40)))
    back = decode_sip(encode_sip(sip)[1])
    assert back == sip and back.gripper is None
    _, w = velocities(back, model_factors("powerbot"))
    assert w == pytest.approx(0.1865)  # the reference's example: 10.69 deg/s


def test_short_or_inconsistent_sip_is_a_protocol_error():
    with pytest.raises(ProtocolError, match="needs at least"):
        decode_sip(b"\x00" * 10)
    data = bytearray(encode_sip(Sip(0, 0, 0, 0, 0))[1])
    data[18] = 3  # claims 3 sonar readings that are not there
    with pytest.raises(ProtocolError, match="sonar"):
        decode_sip(bytes(data))


def test_position_wraps_at_15_bits_and_heading_deltas_normalise():
    assert position_delta(5, 0x7FFB) == 10
    assert position_delta(0x7FFB, 5) == -10
    assert position_delta(0xFFFF, 0x7FFF) == 0  # bit 15 ignored, as ARIA masks it
    step = 2 * math.pi / 4096
    assert heading_delta(1, 4095, step) == pytest.approx(2 * step)  # 0..4095 robots
    assert heading_delta(-2047, 2047, step) == pytest.approx(2 * step)  # +-2048 robots
    assert heading_delta(4095, 1, step) == pytest.approx(-2 * step)


@pytest.mark.parametrize("model", sorted(MODELS))
def test_odometry_follows_a_long_drive_across_every_wrap(model):
    """An emulator-side encoding of a spiral, decoded as ARIA does, gives the pose back."""
    f = model_factors(model)
    odo = SipOdometry(f)
    x = y = th = 0.0
    for k in range(3000):  # 300 s at 0.1 s: ~ 270 m, both counters and the heading wrap often
        v, w = 0.9, 0.35 * math.sin(k / 400.0)
        th += 0.1 * w
        x, y = x + 0.1 * v * math.cos(th), y + 0.1 * v * math.sin(th)
        odo = odo.update(sip_from_motion(x + 5.0, y - 7.0, th + 1.0, v, w, f))
        if k == 0:
            x0, y0, th0 = x, y, th
    assert odo.x == pytest.approx(x - x0, abs=2e-3 * f.dist_conv)
    assert odo.y == pytest.approx(y - y0, abs=2e-3 * f.dist_conv)
    assert odo.theta == pytest.approx(th - th0, abs=2 * f.angle_conv)


def test_negative_velocities_encode_as_signed_wheels():
    f = model_factors("powerbot")
    sip = decode_sip(encode_sip(sip_from_motion(-0.1, -0.2, -0.5, -0.4, -0.3, f))[1])
    v, w = velocities(sip, f)
    assert v == pytest.approx(-0.4, abs=1e-3) and w == pytest.approx(-0.3, abs=2e-3)
    assert sip.left < 0 and sip.right < 0 and sip.th == round(-0.5 / f.angle_conv)


# ARIA's params/powerbot.p AngleConvFactor, 0.26 % short of 2 pi / 4096
ARIA_POWERBOT_ANGLE_CONV = 0.00153


def aria_heading(headings: list[int]) -> float:
    """The heading ARIA's ArRobot shows, degrees: the raw th differences summed (not
    normalised, as processMotorPacket does) times AngleConvFactor, then put in [-180, 180)."""
    total = sum(b - a for a, b in zip(headings, headings[1:]))
    deg = math.degrees(ARIA_POWERBOT_ANGLE_CONV * total)
    return (deg + 180.0) % 360.0 - 180.0


def test_heading_through_zero_reads_in_aria_without_a_jump():
    """+50 deg and back to -50 deg (simpleMotionCommands' turns): the SIP heading is signed
    about 0, as AMRISim's, so ARIA's unnormalised sum never meets a 4096-unit jump, which
    its AngleConvFactor would turn into 359.06 deg, 0.94 deg off."""
    f = model_factors("powerbot")
    turn = [math.radians(d) for d in (*range(0, 51), *range(49, -51, -1))]
    sips = [decode_sip(encode_sip(sip_from_motion(0.0, 0.0, th, 0.0, 0.0, f))[1]) for th in turn]
    assert min(s.th for s in sips) == round(math.radians(-50) / f.angle_conv)
    scale = ARIA_POWERBOT_ANGLE_CONV / f.angle_conv
    assert aria_heading([s.th for s in sips]) == pytest.approx(-50.0 * scale, abs=0.05)
    assert all(-2048 <= s.th < 2048 for s in sips)


def test_identity_strings_and_config_round_trip():
    data = identity_data("afvsc-emulator", "Pioneer", "powerbot")
    assert split_strings(data, 3) == ("afvsc-emulator", "Pioneer", "powerbot")
    with pytest.raises(ProtocolError, match="strings"):
        split_strings(b"abc\x00def", 3)
    values = {"robot_class": "Pioneer", "subclass": "p3dx", "serial": "SIM", "sip_cycle": 100,
              "watchdog": 2000, "trans_vel_top": 9999, "drift_factor": -3, "firmware_version": "S.0"}  # fmt: skip
    got = decode_config(encode_config(values))
    assert {k: got[k] for k in values} == values and got["rot_kp"] == 0
    assert decode_config(b"Pioneer\x00")["serial"] == "" and decode_config(b"")["watchdog"] == 0
    with pytest.raises(ProtocolError, match="unknown CONFIG"):
        encode_config({"colour": 1})


def test_unknown_model_is_named():
    with pytest.raises(ProtocolError, match="unknown robot model 'amigo'"):
        model_factors("amigo")
    assert model_factors("PowerBot").dist_conv == 0.5813


def test_describe_unknown_and_string_commands():
    assert codec.describe_command(Packet(15, codec.str_arg("hi"))) == "CMD15 'hi'"
