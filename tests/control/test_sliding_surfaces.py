import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from afvsc_cli.control.sliding_surfaces import (
    b0s,
    b0s_inverse,
    diagonalised,
    equivalent_control,
    surfaces,
)
from afvsc_cli.errors import SimulationError

LAM = (1.5, 6.0, 1.0)
coord = st.floats(-2.0, 2.0, allow_nan=False)
positive = st.floats(0.1, 10.0)


@given(x_e=coord, y_e=coord, theta_e=coord, l1=positive, l2=positive, l3=positive)
def test_b0s_times_inverse_is_identity_and_sigma_star(x_e, y_e, theta_e, l1, l2, l3):
    lam = (l1, l2, l3)
    if abs(l2 * x_e + l3) < 1e-2:
        return
    b = np.array(b0s(x_e, y_e, lam))
    binv = np.array(b0s_inverse(x_e, y_e, lam))
    np.testing.assert_allclose(b @ binv, np.eye(2), atol=1e-9)
    np.testing.assert_allclose(binv @ b, np.eye(2), atol=1e-9)
    sigma = np.array(surfaces(x_e, y_e, theta_e, lam))
    np.testing.assert_allclose(sigma, [l1 * x_e, l2 * y_e + l3 * theta_e])
    np.testing.assert_allclose(diagonalised(*sigma, x_e, y_e, lam), b.T @ sigma, atol=1e-12)


def test_equivalent_control_cancels_a0s():
    # With v = -B0s^-1 A0s, sigma_dot = A0s + B0s v = 0 (14), checked on the error dynamics (8).
    x_e, y_e, th_e, v_r, w_r = 0.1, -0.05, 0.2, 0.3, 0.4
    v, w = equivalent_control(x_e, y_e, th_e, v_r, w_r, LAM)
    xd = w * y_e - v + v_r * np.cos(th_e)
    yd = -w * x_e + v_r * np.sin(th_e)
    thd = w_r - w
    assert LAM[0] * xd == pytest.approx(0.0, abs=1e-12)
    assert LAM[1] * yd + LAM[2] * thd == pytest.approx(0.0, abs=1e-12)


def test_singular_region_of_18_raises():
    with pytest.raises(SimulationError, match="singular"):
        b0s_inverse(-1.0 / 6.0, 0.1, LAM)
