"""The probe's excitation schedule: its parts, seeding, and that it keeps the robot near."""

import numpy as np
import pytest

from afvsc_cli.cli.probe import parse_parts
from afvsc_cli.robot.excitation import PARTS, Limits, excitation

LIMITS = Limits(v=0.4, omega=0.9, omega_beyond=2.3)
CYCLE = 0.1


def one(part, seed=0):
    return excitation((part,), LIMITS, seed, CYCLE)


def path(e):
    """The unicycle path of the commands taken exactly (no ramps, arcs integrated exactly)."""
    x = y = th = 0.0
    xs, ys = [], []
    for v, w in zip(e.v, e.omega):
        d = w * e.cycle
        if abs(d) < 1e-12:
            x, y = x + v * e.cycle * np.cos(th), y + v * e.cycle * np.sin(th)
        else:
            x, y = (
                x + v / w * (np.sin(th + d) - np.sin(th)),
                y - v / w * (np.cos(th + d) - np.cos(th)),
            )
        th += d
        xs.append(x)
        ys.append(y)
    return np.array(xs), np.array(ys)


def test_every_part_starts_and_ends_at_rest_and_the_whole_takes_about_a_minute():
    for part in PARTS:
        e = one(part)
        assert e.v[0] == e.omega[0] == 0.0 and e.v[-1] == e.omega[-1] == 0.0, part
        assert np.all(e.part == 0)
    full = excitation(PARTS, LIMITS, 0, CYCLE)
    assert 40.0 <= full.duration <= 65.0
    assert full.cycles == round(full.duration / CYCLE)
    assert list(np.unique(full.part)) == list(range(len(PARTS)))
    assert full.command(full.cycles + 5) == (0.0, 0.0, len(PARTS) - 1)  # at rest after the end


def test_steps_go_up_and_down_with_the_same_sign():
    for part, key in (("rotation-steps", "omega"), ("translation-steps", "v")):
        x = getattr(one(part), key)
        levels = x[np.concatenate([[True], x[1:] != x[:-1]])]  # each new command once
        amplitude = getattr(LIMITS, key)
        assert list(levels[:4]) == pytest.approx([0.0, amplitude, amplitude / 3, 0.0]), part


def test_reversals_jump_to_the_opposite_sign():
    for part, key in (("rotation-reversal", "omega"), ("translation-reversal", "v")):
        x = getattr(one(part), key)
        jumps = np.flatnonzero(x[1:] * x[:-1] < 0)
        assert len(jumps) == 1 and x[jumps[0]] == -x[jumps[0] + 1] != 0, part


def test_chatter_flips_sign_every_cycle_in_place():
    e = one("chatter")
    moving = e.omega[e.omega != 0]
    assert len(moving) >= 20 and np.all(moving[1:] * moving[:-1] < 0)
    assert np.all(e.v == 0)


def test_the_cap_part_asks_for_more_than_the_cap():
    e = one("rotation-cap")
    assert e.omega.max() == LIMITS.omega_beyond and np.all(e.v == 0)
    assert np.count_nonzero(e.omega == LIMITS.omega_beyond) * CYCLE >= 2.0  # long enough to plateau


def test_the_random_part_is_seeded_and_retraces_its_path():
    a, b, c = one("random", 1), one("random", 1), one("random", 2)
    assert np.array_equal(a.v, b.v) and np.array_equal(a.omega, b.omega)
    assert not np.array_equal(a.v, c.v)
    assert np.all(np.abs(a.v) <= LIMITS.v) and np.all(np.abs(a.omega) <= LIMITS.omega)
    assert len(np.unique(a.v)) > 10  # not a handful of levels
    x, y = path(a)
    assert np.hypot(x[-1], y[-1]) < 1e-9  # back where it started, commands taken exactly


def test_the_whole_schedule_stays_within_a_small_area():
    for seed in range(20):
        x, y = path(excitation(PARTS, LIMITS, seed, CYCLE))
        assert np.hypot(x, y).max() < 1.2
        assert np.hypot(x[-1], y[-1]) < 1e-6


def test_parse_parts():
    assert parse_parts("all") == PARTS
    assert parse_parts(" chatter, random,chatter") == ("chatter", "random")
    for bad in ("", "chatter,spin", "all,chatter"):
        with pytest.raises(ValueError, match="--schedule: unknown part"):
            parse_parts(bad)
