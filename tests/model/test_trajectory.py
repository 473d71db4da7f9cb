import math

import numpy as np

from afvsc_cli.config import CircleTrajectory, EightTrajectory, LineTrajectory
from afvsc_cli.model.trajectory import reference


def test_eight_matches_closed_form_of_41():
    t = np.linspace(0.0, 50.0, 2001)
    r = reference(EightTrajectory(), t)
    a = 2 * math.pi * (t + 12.5) / 50
    np.testing.assert_allclose(r.x, -1.5 * np.cos(a), atol=1e-12)
    np.testing.assert_allclose(r.y, -1.5 * np.sin(2 * a), atol=1e-12)
    xd = 3 * math.pi / 50 * np.sin(a)  # (41) as printed
    yd = -6 * math.pi / 50 * np.cos(2 * a)
    np.testing.assert_allclose(r.v, np.hypot(xd, yd), atol=1e-12)
    np.testing.assert_allclose(r.theta, np.arctan2(yd, xd), atol=1e-12)


def test_eight_velocities_are_consistent_with_the_path():
    t = np.linspace(0.0, 50.0, 200001)
    r = reference(EightTrajectory(), t)
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(r.x, dt)[1:-1], (r.v * np.cos(r.theta))[1:-1], atol=1e-6)
    np.testing.assert_allclose(np.gradient(r.y, dt)[1:-1], (r.v * np.sin(r.theta))[1:-1], atol=1e-6)
    dtheta = np.diff(np.unwrap(r.theta)) / dt
    np.testing.assert_allclose(dtheta, 0.5 * (r.omega[1:] + r.omega[:-1]), atol=1e-5)


def test_eight_speed_ranges_as_paper_notes_item_1():
    r = reference(EightTrajectory(), np.linspace(0.0, 50.0, 50001))
    assert 0.12 < r.v.min() < 0.14 and 0.41 < r.v.max() < 0.43
    assert 0.72 < r.omega.max() < 0.74 and -0.74 < r.omega.min() < -0.72


def test_eight_closes_after_one_lap_and_starts_at_origin():
    r = reference(EightTrajectory(), np.array([0.0, 50.0]))
    assert abs(r.x[0]) < 1e-12 and abs(r.y[0]) < 1e-12
    assert abs(r.x[1] - r.x[0]) < 1e-9 and abs(r.y[1] - r.y[0]) < 1e-9


def test_circle_and_line():
    c = reference(CircleTrajectory(radius=2.0, speed=0.5), np.linspace(0, 10, 11))
    np.testing.assert_allclose(np.hypot(c.x, c.y), 2.0)
    np.testing.assert_allclose(c.omega, 0.25)
    ln = reference(LineTrajectory(speed=0.2, heading=math.pi / 2), np.array([0.0, 5.0]))
    np.testing.assert_allclose([ln.x[1], ln.y[1]], [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(ln.omega, 0.0)
