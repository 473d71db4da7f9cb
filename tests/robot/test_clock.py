"""The robot code's clock: the wall clock, or N times faster for the emulator and a client
tried against it; a fast client drives nothing but the emulator."""

import socket
import time

import pytest
from robot_helpers import EIGHT, fake_peer, recv_until_closed, run_afvsc

from afvsc_cli.errors import RobotLinkError
from afvsc_cli.robot.clock import RATE_VARIABLE, Clock, rate_from_environment
from afvsc_cli.robot.protocol import codec
from afvsc_cli.robot.protocol.parser import PacketParser
from afvsc_cli.robot.protocol.sip import identity_data


def test_a_fast_clock_runs_rate_times_the_wall_clock():
    clock, wall = Clock(4.0), time.monotonic()
    start = clock.monotonic()
    clock.sleep(0.2)  # 0.05 s of wall-clock time
    elapsed, wall_elapsed = clock.monotonic() - start, time.monotonic() - wall
    assert 0.04 <= wall_elapsed < 0.15
    assert elapsed == pytest.approx(4.0 * wall_elapsed, rel=0.05)
    a, b = socket.socketpair()
    with a, b:
        t0 = time.monotonic()
        assert clock.select([a], 0.2) == []  # nothing to read: 0.05 s of wall-clock time
        assert time.monotonic() - t0 < 0.15
        b.send(b"x")
        assert clock.select([a], 10.0) == [a]


@pytest.mark.parametrize("text", ["fast", "0", "-2", "1e6", "nan"])
def test_a_bad_rate_is_named(monkeypatch, text):
    monkeypatch.setenv(RATE_VARIABLE, text)
    with pytest.raises(RobotLinkError, match=f"{RATE_VARIABLE}='{text}': expected a number"):
        rate_from_environment()


def test_no_rate_is_the_wall_clock(monkeypatch):
    monkeypatch.delenv(RATE_VARIABLE, raising=False)
    assert rate_from_environment() == 1.0
    Clock(1.0).check_peer("AMRISim")  # the wall clock drives anything


def test_a_fast_client_refuses_a_peer_that_is_not_the_emulator(tmp_path):
    def amrisim(data: bytes) -> bytes:
        out = b""
        for p in PacketParser().feed(data):
            if p.id in (0, 1) and not p.data:
                out += codec.frame(p.id)
            elif p.id == 2 and not p.data:
                out += codec.frame(2, identity_data("AMRISim", "Pioneer", "powerbot"))
        return out

    with fake_peer(lambda conn: recv_until_closed(conn, 5, amrisim)) as url:
        r = run_afvsc("run-robot", EIGHT, "--port", url, "--out", tmp_path / "o", rate=5)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip() == (
        f"afvsc: {RATE_VARIABLE}=5: the peer 'AMRISim' is not the emulator; a robot runs on "
        "the wall clock (unset the variable)"
    )
    assert not (tmp_path / "o").exists()  # refused before anything was opened or written


def test_a_bad_rate_stops_run_robot_before_the_port_opens(tmp_path):
    r = run_afvsc("run-robot", EIGHT, "--port", "/dev/nonexistent", "--out", tmp_path, rate=0)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert f"{RATE_VARIABLE}='0': expected a number" in r.stderr
