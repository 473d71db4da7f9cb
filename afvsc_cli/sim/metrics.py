"""Run metrics: the paper's RMS, chattering indices and control effort."""

from __future__ import annotations

import numpy as np

# High-frequency share: power above this frequency. The eight's reference has its content
# below about 0.2 Hz (a 50 s lap and its first harmonics), the 100 ms packet cycle puts the
# Nyquist frequency at 5 Hz: 1 Hz separates tracking from switching at either sample rate.
HF_CUTOFF_HZ = 1.0


def rms(x: np.ndarray) -> float:
    """RMS = sqrt(sum x_i^2 / T) over all T samples (Section 5.1)."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x)))


def total_variation_rate(u: np.ndarray, duration: float) -> float:
    """Chattering index: sum_k |u_{k+1} - u_k| / duration (units of u per second).

    A smooth signal scores about its own swing per lap; a signal switching by g every
    sample scores about 2 g / dt.
    """
    u = np.asarray(u, dtype=float)
    return float(np.sum(np.abs(np.diff(u))) / duration) if len(u) > 1 else 0.0


def high_frequency_share(u: np.ndarray, period: float, cutoff: float = HF_CUTOFF_HZ) -> float:
    """Share of the signal's power above `cutoff` Hz, in [0, 1].

    Periodogram of the whole run (Hann window, mean removed: one segment, so the eight's
    0.02-0.04 Hz content is resolved, not cut into pieces); the share is the power above the
    cutoff over the total power. 0 for a constant signal.
    """
    from scipy.signal import periodogram  # here: scipy.signal takes a while to import

    u = np.asarray(u, dtype=float)
    if len(u) < 4:
        return 0.0
    f, p = periodogram(u, fs=1.0 / period, window="hann", detrend="constant")
    total = float(np.sum(p))
    return float(np.sum(p[f > cutoff]) / total) if total > 0.0 else 0.0


def sign_changes_per_second(u: np.ndarray, duration: float) -> float:
    """How often u changes sign, per second; exact zeros are skipped (they are no side)."""
    s = np.sign(np.asarray(u, dtype=float))
    s = s[s != 0.0]
    return float(np.count_nonzero(s[1:] != s[:-1]) / duration) if len(s) > 1 else 0.0


def reversals_per_second(u: np.ndarray, duration: float) -> float:
    """How often u changes direction (sign changes of its increments), per second: a
    zigzag counts whatever the signal's offset, a smooth lap only at its extrema."""
    return sign_changes_per_second(np.diff(np.asarray(u, dtype=float)), duration)


def saturated_time(u: np.ndarray, limit: float, period: float) -> float:
    """Time spent with |u| at or beyond `limit`, s (each sample stands for one period)."""
    return float(np.count_nonzero(np.abs(np.asarray(u, dtype=float)) >= limit) * period)
