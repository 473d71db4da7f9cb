"""Time series of the per-step disturbances of one run, drawn reproducibly from its seed.

tau_p of (3) = step + sinusoid + band-limited noise; velocity sensor noise; odometric heading
drift. Each random source has its own stream, numpy.random.default_rng([seed, stream]), and
draws all its samples at once in a fixed order, so a seed reproduces a run bit for bit, a
shorter run is a prefix of a longer one, and one source never shifts another's draws.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Disturbances, FirmwareTiming, Odometry, TorqueNoise
from .plant import StepDisturbance

STREAM_TORQUE, STREAM_VELOCITY, STREAM_DRIFT = 1, 2, 3


def band_limited_noise(rng: np.random.Generator, n: int, dt: float, c: TorqueNoise) -> np.ndarray:
    """(n, 2) first-order low-pass Gaussian noise, stationary from the first sample:
    y_k = a y_(k-1) + std sqrt(1 - a^2) w_k, a = exp(-2 pi bandwidth dt)."""
    from scipy.signal import lfilter  # here: scipy.signal takes a while to import

    w = rng.standard_normal((n, 2))
    a = math.exp(-2.0 * math.pi * c.bandwidth * dt)
    out = np.empty((n, 2))
    for j, std in enumerate(c.std):
        y0 = std * w[0, j]
        rest = lfilter([std * math.sqrt(1.0 - a * a)], [1.0, -a], w[1:, j], zi=[a * y0])[0]
        out[:, j] = np.concatenate(([y0], rest))
    return out


def torque_series(d: Disturbances, n: int, dt: float) -> np.ndarray:
    """tau_p [force N, torque N m] at t_k = k dt, shape (n, 2)."""
    t = np.arange(n) * dt
    c = d.torque
    out = np.zeros((n, 2))
    out += np.outer(t >= c.step.start, c.step.amplitude)
    phase = 2.0 * math.pi * c.sinusoid.frequency * t + c.sinusoid.phase
    out += np.outer(np.sin(phase), c.sinusoid.amplitude)
    if any(c.noise.std):
        out += band_limited_noise(np.random.default_rng([d.seed, STREAM_TORQUE]), n, dt, c.noise)
    return out


def random_sources(
    d: Disturbances, odometry: Odometry | None = None, timing: FirmwareTiming | None = None
) -> list[str]:
    """The random sources a run draws from `d.seed` (empty: the seed changes nothing); the
    realistic scenario's timing (model/command_timing.py) is one unless fixed."""
    sources = []
    if any(d.torque.noise.std):
        sources.append("disturbances.torque.noise")
    if any(d.velocity_noise):
        sources.append("disturbances.velocity_noise")
    if odometry is not None and odometry.heading_random_walk:
        sources.append("realistic.firmware.odometry.heading_random_walk")
    if timing is not None and (timing.phase[1] > timing.phase[0] or timing.phase_walk > 0):
        sources.append("realistic.firmware.timing")
    return sources


def active_sources(d: Disturbances, odometry: Odometry | None = None) -> tuple[bool, bool, bool]:
    """Which per-step sources act: (tau_p, velocity noise, odometric heading drift)."""
    drift = odometry.heading_random_walk if odometry is not None else 0.0
    return d.torque.active, any(d.velocity_noise), bool(drift)


def disturbance_table(
    d: Disturbances, n: int, dt: float, odometry: Odometry | None = None
) -> np.ndarray | None:
    """(n, 5) per integration step: force, torque, noise_v, noise_omega, heading drift (the
    fields of StepDisturbance), or None when nothing acts per step."""
    torque, noise, drift = active_sources(d, odometry)
    if not (torque or noise or drift):
        return None
    cols = [torque_series(d, n, dt)]
    if noise:
        rng = np.random.default_rng([d.seed, STREAM_VELOCITY])
        cols.append(rng.standard_normal((n, 2)) * np.asarray(d.velocity_noise))
    else:
        cols.append(np.zeros((n, 2)))
    if drift:
        assert odometry is not None
        rng = np.random.default_rng([d.seed, STREAM_DRIFT])
        cols.append(rng.standard_normal((n, 1)) * (odometry.heading_random_walk * math.sqrt(dt)))
    else:
        cols.append(np.zeros((n, 1)))
    return np.hstack(cols)


def step_disturbances(
    d: Disturbances, n: int, dt: float, odometry: Odometry | None = None
) -> list[StepDisturbance] | None:
    """One StepDisturbance per integration step, or None when nothing acts per step."""
    table = disturbance_table(d, n, dt, odometry)
    return None if table is None else [StepDisturbance(*row) for row in table.tolist()]
