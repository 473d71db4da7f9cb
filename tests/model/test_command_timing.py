"""The drawn timing: late cycles from the phase, the first command's extra cycle
(start_late, its own stream) and given late cycles replacing the drawn ones."""

import numpy as np
import pytest

from afvsc_cli.config import FirmwareTiming
from afvsc_cli.model.command_timing import draw_timing

N = 500


def test_start_late_makes_the_first_command_late_and_nothing_else():
    never = FirmwareTiming(late_window=0.0, start_late=0.0)
    first = FirmwareTiming(late_window=0.0, start_late=1.0)
    for seed in range(20):
        assert not draw_timing(never, seed, N, 1, delay=1).late.any()
        late = draw_timing(first, seed, N, 1, delay=1).late
        assert np.flatnonzero(late).tolist() == [1]  # the cycle the first command takes over
        assert np.flatnonzero(draw_timing(first, seed, N, 1, delay=3).late).tolist() == [3]


def test_start_late_is_drawn_at_its_rate_from_its_own_stream():
    half = FirmwareTiming(late_window=0.2, start_late=0.5)
    none = FirmwareTiming(late_window=0.2, start_late=0.0)
    hits = 0
    for seed in range(2000):
        a, b = draw_timing(half, seed, N, 1), draw_timing(none, seed, N, 1)
        assert np.array_equal(a.phase, b.phase)  # the phase's draws do not move
        assert np.array_equal(np.delete(a.late, 1), np.delete(b.late, 1))
        hits += bool(a.late[1] and not b.late[1])
    # the first command is late at start_late where the phase alone would not make it so:
    # 0.5 x (1 - 0.2) = 0.4 of the seeds; 2000 draws give a standard error of 0.011
    assert hits / 2000 == pytest.approx(0.4, abs=0.04)


def test_given_late_cycles_replace_the_drawn_ones():
    given = FirmwareTiming(late_window=0.5, start_late=1.0, late_cycles=(0, 7, 8, 499, 900))
    t = draw_timing(given, 4, N, 1)
    assert np.flatnonzero(t.late).tolist() == [0, 7, 8, 499]  # beyond the run: ignored
    drawn = draw_timing(FirmwareTiming(late_window=0.5, start_late=1.0), 4, N, 1)
    assert np.array_equal(t.phase, drawn.phase)
    with pytest.raises(ValueError):
        FirmwareTiming(late_cycles=(-1,))
