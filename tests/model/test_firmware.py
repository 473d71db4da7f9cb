import numpy as np
import pytest

from afvsc_cli.config import Firmware as FirmwareConfig
from afvsc_cli.config import Robot
from afvsc_cli.model.firmware import Firmware, ramp
from afvsc_cli.ops import ARRAY


def _drive(fw, v_cmd, w_cmd, seconds, dt=0.005, state=None):
    loop = fw.loop
    s = state or fw.initial_state(0.0, 0.0, 0.0)
    outs = []
    for _ in range(int(round(seconds / dt))):
        out, s = fw.step(s, v_cmd, w_cmd, dt, loop)
        outs.append(out)
    return s, outs


def test_ramp_uses_accel_up_and_decel_down():
    assert ramp(0.0, 1.0, 0.3, 0.6, 0.1) == pytest.approx(0.03)  # from rest: accelerating
    assert ramp(0.5, 0.0, 0.3, 0.6, 0.1) == pytest.approx(0.44)  # slowing down
    assert ramp(0.5, -1.0, 0.3, 0.6, 0.1) == pytest.approx(0.44)  # reversing: decel first
    assert ramp(0.5, 0.51, 0.3, 0.6, 0.1) == pytest.approx(0.51)  # within one step
    got = ramp(np.array([0.0, 0.5, -0.5]), np.array([1.0, 0.0, -1.0]), 0.3, 0.6, 0.1, ARRAY)
    np.testing.assert_allclose(got, [0.03, 0.44, -0.53])


def test_velocity_follows_the_ramp_and_reaches_the_command():
    fw = Firmware(Robot(), FirmwareConfig())
    s, _ = _drive(fw, 0.6, 0.0, 1.0)
    assert s.v_set == pytest.approx(0.3, abs=1e-9)  # 0.3 m/s^2 for 1 s
    assert s.plant.v == pytest.approx(0.3, abs=0.01)
    s, _ = _drive(fw, 0.6, 0.0, 2.0, state=s)
    assert s.plant.v == pytest.approx(0.6, abs=0.01)


def test_commands_are_capped_and_torques_saturate():
    fw = Firmware(Robot(), FirmwareConfig(trans_accel=50.0, rot_accel=50.0))
    s, outs = _drive(fw, 5.0, 5.0, 3.0)
    assert s.v_set == pytest.approx(2.0) and s.omega_set == pytest.approx(1.74)
    taus = np.array([o.extra for o in outs])
    assert np.abs(taus).max() == pytest.approx(Robot().max_wheel_torque)


def test_with_accelerations_changes_the_ramp():
    fw = Firmware(Robot(), FirmwareConfig()).with_accelerations(trans_accel=0.1)
    s, _ = _drive(fw, 1.0, 0.0, 1.0)
    assert s.v_set == pytest.approx(0.1, abs=1e-9)
