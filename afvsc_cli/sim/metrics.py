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
    u = np.asarray(u, dtype=float)
    if len(u) < 4:
        return 0.0
    f, p = periodogram(u, 1.0 / period)
    total = float(np.sum(p))
    return float(np.sum(p[f > cutoff]) / total) if total > 0.0 else 0.0


def periodogram(u: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density of u sampled at fs Hz, mean removed, periodic Hann
    window (scipy.signal.periodogram(u, fs, window="hann", detrend="constant"), by numpy's
    FFT): P_k = c |FFT(w (u - mean u))_k|^2 / (fs sum w^2), c = 2 but at DC and Nyquist."""
    n = len(u)
    w = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)  # scipy's get_window("hann", n)
    spectrum = np.fft.rfft(w * (u - np.mean(u)))
    p = (spectrum.real**2 + spectrum.imag**2) / (fs * np.sum(w * w))
    p[1 : None if n % 2 else -1] *= 2.0
    return np.fft.rfftfreq(n, 1.0 / fs), p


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
