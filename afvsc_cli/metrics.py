"""Run metrics: the paper's RMS and chattering indices."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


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


def tracking_summary(
    xy_e: ArrayLike, theta_e: ArrayLike, v_c: ArrayLike, omega_c: ArrayLike, duration: float
) -> dict[str, float]:
    """The RMS and chattering entries of summary.json, as `simulate` writes them."""
    v_c, omega_c = np.asarray(v_c, dtype=float), np.asarray(omega_c, dtype=float)
    return {
        "rms_xy_e": rms(np.asarray(xy_e, dtype=float)),
        "rms_theta_e": rms(np.asarray(theta_e, dtype=float)),
        "chattering_v_c": total_variation_rate(v_c, duration),
        "chattering_omega_c": total_variation_rate(omega_c, duration),
        "max_abs_v_c": float(np.max(np.abs(v_c))),
        "max_abs_omega_c": float(np.max(np.abs(omega_c))),
    }
