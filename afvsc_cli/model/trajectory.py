"""Reference trajectories of the virtual robot (6): t -> pose and velocities."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import CircleTrajectory, EightTrajectory, LineTrajectory, Trajectory


@dataclass(frozen=True)
class Reference:
    """Reference posture q_r and velocities v_r at the times t (arrays of equal length)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    omega: np.ndarray


def _from_derivatives(
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    xd: np.ndarray,
    yd: np.ndarray,
    xdd: np.ndarray,
    ydd: np.ndarray,
) -> Reference:
    speed2 = xd * xd + yd * yd
    theta = np.arctan2(yd, xd)  # docs/model.md, gap 1
    v = np.sqrt(speed2)  # (41)
    omega = (xd * ydd - yd * xdd) / speed2  # (41), corrected: docs/model.md, gap 1
    return Reference(t=t, x=x, y=y, theta=theta, v=v, omega=omega)


def eight(t: np.ndarray, p: EightTrajectory) -> Reference:
    """Eight-shape trajectory (41), integrated in closed form (docs/model.md, gap 2)."""
    a = 2.0 * np.pi * (t + p.phase) / p.period
    wa = 2.0 * np.pi / p.period
    x = -p.x_amplitude * np.cos(a)
    y = -p.y_amplitude * np.sin(2.0 * a)
    xd = p.x_amplitude * wa * np.sin(a)  # (41): 3 pi/50 sin(2 pi (t + 50/4)/50)
    yd = -2.0 * p.y_amplitude * wa * np.cos(2.0 * a)  # (41): -6 pi/50 cos(4 pi (t + 50/4)/50)
    xdd = p.x_amplitude * wa * wa * np.cos(a)
    ydd = 4.0 * p.y_amplitude * wa * wa * np.sin(2.0 * a)
    return _from_derivatives(t, x, y, xd, yd, xdd, ydd)


def circle(t: np.ndarray, p: CircleTrajectory) -> Reference:
    """Circle of the given radius about the origin, counter-clockwise from (radius, 0)."""
    w = p.speed / p.radius
    a = w * t
    x, y = p.radius * np.cos(a), p.radius * np.sin(a)
    xd, yd = -p.speed * np.sin(a), p.speed * np.cos(a)
    xdd, ydd = -p.speed * w * np.cos(a), -p.speed * w * np.sin(a)
    return _from_derivatives(t, x, y, xd, yd, xdd, ydd)


def line(t: np.ndarray, p: LineTrajectory) -> Reference:
    """Straight line from the origin at constant speed and heading."""
    c, s = np.cos(p.heading), np.sin(p.heading)
    zero = np.zeros_like(t)
    return _from_derivatives(
        t, p.speed * c * t, p.speed * s * t, p.speed * c + zero, p.speed * s + zero, zero, zero
    )


def reference(trajectory: Trajectory, t: np.ndarray) -> Reference:
    """The reference of any configured trajectory kind at the times t."""
    t = np.asarray(t, dtype=float)
    if isinstance(trajectory, EightTrajectory):
        return eight(t, trajectory)
    if isinstance(trajectory, CircleTrajectory):
        return circle(t, trajectory)
    return line(t, trajectory)
