"""Run metrics: the paper's RMS and chattering indices."""

from __future__ import annotations

import numpy as np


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
