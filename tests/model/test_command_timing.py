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


SPREAD = FirmwareTiming(late_share=(0.8, 1.2), late_spell=(8.0, 0.6))


def test_the_spread_draws_each_runs_share_and_spells_from_the_seed_alone():
    """late_share: the late cycles come from stream 7 (reproducible, the phase's draws
    unmoved); the per-run shares spread as Beta(a, b) and the spells are long."""
    a = draw_timing(SPREAD, 3, N, 1)
    assert np.array_equal(a.late, draw_timing(SPREAD, 3, N, 1).late)
    assert np.array_equal(a.phase, draw_timing(FirmwareTiming(), 3, N, 1).phase)
    shares, spells = [], []
    for seed in range(300):
        late = draw_timing(SPREAD.model_copy(update={"start_late": 0.0}), seed, 1000, 1).late
        shares.append(late.mean())
        starts = int(np.sum(late[1:] & ~late[:-1]) + late[0])
        if starts:
            spells.append(late.sum() / starts)
    # Beta(0.8, 1.2): mean 0.4, sd 0.28; 300 runs give a standard error of 0.016
    assert np.mean(shares) == pytest.approx(0.4, abs=0.05)
    assert np.std(shares) == pytest.approx(0.283, abs=0.04)
    assert np.median(spells) > 4.0  # independent cycles would give spells of 1/(1 - share)


def test_late_spell_needs_late_share_and_a_cycle():
    with pytest.raises(ValueError):
        FirmwareTiming(late_spell=(5.0, 0.5))
    with pytest.raises(ValueError):
        FirmwareTiming(late_share=(1.0, 1.0), late_spell=(0.5, 0.5))
