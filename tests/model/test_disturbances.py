import hashlib
import math
from pathlib import Path

import numpy as np
import pytest

from afvsc_cli.config import Experiment, Robot, load_experiment
from afvsc_cli.config import Firmware as FirmwareConfig
from afvsc_cli.config.scenarios import Disturbances, TorqueNoise
from afvsc_cli.errors import ConfigError
from afvsc_cli.model.disturbances import band_limited_noise, step_disturbances, torque_series
from afvsc_cli.model.firmware import Firmware
from afvsc_cli.sim.simulator import simulate

ROOT = Path(__file__).resolve().parents[2]
DURATION = 20.0  # s: the reaching phase and the first turns, where the disturbances bite


@pytest.fixture(scope="module")
def realistic():
    return load_experiment(ROOT / "configs" / "eight-realistic.yaml")


def _with(exp, **disturbances):
    d = Disturbances.model_validate(exp.disturbances.model_dump() | disturbances)
    return exp.model_copy(update={"disturbances": d})


def _summary(exp, name="vsc"):
    return simulate(exp.for_controller(name, DURATION)).summary()


@pytest.fixture(scope="module")
def base(realistic):
    return _summary(realistic)


def test_payload_raises_rms_and_torque_effort(realistic, base):
    s = _summary(_with(realistic, payload_mass=100.0))
    assert s["rms_xy_e"] > base["rms_xy_e"] and s["rms_theta_e"] > base["rms_theta_e"]
    assert s["rms_tau_r"] > 1.5 * base["rms_tau_r"]


def test_inertia_mismatch_raises_orientation_error(realistic, base):
    s = _summary(_with(realistic, inertia_factor=2.0))
    assert s["rms_theta_e"] > base["rms_theta_e"] and s["rms_tau_r"] > base["rms_tau_r"]


def test_slip_is_invisible_to_odometry_but_not_to_the_truth(realistic, base):
    s = _summary(_with(realistic, slip=(0.1, 0.1)))
    assert s["rms_xy_e_odometric"] == pytest.approx(base["rms_xy_e_odometric"], rel=1e-12)
    assert s["rms_xy_e"] > 1.5 * base["rms_xy_e"]


def test_slip_raises_rms_in_the_ideal_scenario(eight):
    ideal = _summary(eight)
    for slip in ((0.1, 0.1), (0.1, 0.0)):
        assert _summary(_with(eight, slip=slip))["rms_xy_e"] > ideal["rms_xy_e"]


@pytest.mark.parametrize(
    "torque",
    [
        {"step": {"amplitude": (150.0, 20.0), "start": 0.0}},
        {"sinusoid": {"amplitude": (150.0, 20.0), "frequency": 0.5}},
        {"noise": {"std": (150.0, 20.0), "bandwidth": 2.0}},
    ],
)  # fmt: skip
def test_disturbance_torques_raise_rms_and_effort(realistic, base, torque):
    s = _summary(_with(realistic, torque=torque))
    assert s["rms_xy_e"] > base["rms_xy_e"] and s["rms_tau_r"] > 1.5 * base["rms_tau_r"]


def test_velocity_sensor_noise_raises_rms_and_effort(realistic, base):
    s = _summary(_with(realistic, velocity_noise=(0.05, 0.1)))
    assert s["rms_xy_e"] > base["rms_xy_e"] and s["rms_tau_r"] > 2 * base["rms_tau_r"]


def test_odometric_drift_separates_odometry_from_the_truth(realistic, base):
    fw = realistic.realistic.firmware
    odo = fw.odometry.model_copy(update={"heading_random_walk": 0.02})
    exp = realistic.model_copy(update={"realistic": realistic.realistic.model_copy(
        update={"firmware": fw.model_copy(update={"odometry": odo})})})  # fmt: skip
    s = _summary(exp)
    assert s["rms_xy_e"] > base["rms_xy_e"]
    assert abs(s["rms_xy_e"] - s["rms_xy_e_odometric"]) > 0.01


def test_same_seed_same_csv_different_seed_different_csv(realistic):
    noisy = {"velocity_noise": (0.02, 0.05), "torque": {"noise": {"std": (50.0, 5.0)}}}
    runs = {}
    for seed in (1, 1, 2):
        r = simulate(_with(realistic, seed=seed, **noisy).for_controller("afvsc", 5.0))
        runs.setdefault(seed, []).append(hashlib.sha256(r.data.tobytes()).hexdigest())
    assert runs[1][0] == runs[1][1] and runs[1][0] != runs[2][0]


def test_each_random_source_has_its_own_stream():
    d = Disturbances(seed=3, velocity_noise=(0.1, 0.1))
    both = Disturbances(seed=3, velocity_noise=(0.1, 0.1), torque={"noise": {"std": (1.0, 1.0)}})
    a, b = step_disturbances(d, 100, 0.005), step_disturbances(both, 100, 0.005)
    assert a is not None and b is not None
    assert [s.noise_v for s in a] == [s.noise_v for s in b]  # unchanged by the torque noise
    assert step_disturbances(Disturbances(), 100, 0.005) is None


def test_band_limited_noise_is_stationary_and_a_shorter_run_is_a_prefix():
    c = TorqueNoise(std=(3.0, 0.5), bandwidth=2.0)
    long = band_limited_noise(np.random.default_rng([0, 1]), 200_000, 0.005, c)
    short = band_limited_noise(np.random.default_rng([0, 1]), 1000, 0.005, c)
    np.testing.assert_allclose(long[:1000], short, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(long.std(axis=0), [3.0, 0.5], rtol=0.05)
    lag = int(round(1 / (2 * math.pi * 2.0) / 0.005))  # one filter time constant
    corr = np.corrcoef(long[:-lag, 0], long[lag:, 0])[0, 1]
    assert corr == pytest.approx(math.exp(-1), abs=0.05)


def test_torque_step_and_sinusoid_series():
    d = Disturbances(torque={"step": {"amplitude": (10.0, 1.0), "start": 1.0},
                             "sinusoid": {"amplitude": (0.0, 2.0), "frequency": 1.0}})  # fmt: skip
    tau = torque_series(d, 400, 0.005)
    assert tau[199, 0] == 0.0 and tau[200, 0] == 10.0
    assert tau[50, 1] == pytest.approx(2.0 * math.sin(2 * math.pi * 0.25))


def test_dynamic_disturbances_on_the_kinematic_plant_are_refused(eight):
    data = eight.as_dict() | {"plant": {"kind": "kinematic"}, "disturbances": {"payload_mass": 50}}
    with pytest.raises(
        ValueError, match="disturbances.payload_mass: the kinematic plant has no dynamics"
    ):
        Experiment.model_validate(data)
    with pytest.raises(ConfigError, match=r"x\.yaml: disturbances\.payload_mass: must be <= 100"):
        from afvsc_cli.config import parse_experiment

        parse_experiment(eight.as_dict() | {"disturbances": {"payload_mass": 150}}, "x.yaml")


def test_firmware_default_behaviour_is_unchanged():
    # repr of a 20 s drive, recorded before payload, disturbances, slip and odometry existed
    fw = Firmware(Robot(), FirmwareConfig())
    loop, s, vals = fw.loop, fw.initial_state(0.1, -0.2, 0.3), []
    for k in range(4000):
        t = k * 0.005
        v = 0.8 * math.sin(0.7 * t) + (0.5 if k % 37 < 18 else -0.5)
        out, s = fw.step(s, v, 2.5 * math.cos(1.3 * t), 0.005, loop)
        p = s.plant
        vals.append((out.v, out.omega, *out.extra, p.x, p.y, p.theta, s.v_set, s.omega_set))
    digest = hashlib.sha256(repr(vals).encode()).hexdigest()
    assert digest == "96826c0636f2839750241e3ee4c965b5499c08aa879e3e0dfe16c2d1d464fb01"


def test_firmware_odometry_counts_whole_ticks_and_follows_the_wheels():
    fw = Firmware(Robot(), FirmwareConfig())
    loop, s = fw.loop, fw.initial_state(0.0, 0.0, 0.0)
    for _ in range(1000):  # 5 s of a gentle curve
        _, s = fw.step(s, 0.3, 0.2, 0.005, loop)
    odo = s.odometry
    assert odo.ticks_r == math.floor(odo.travel_r / 0.0005813)
    x, y, th = fw.odometry_pose(s)
    assert math.hypot(x - s.plant.x, y - s.plant.y) < 0.003 and abs(th - s.plant.theta) < 0.005
    slipping = Firmware(Robot(), FirmwareConfig(), Disturbances(slip=(0.2, 0.2)))
    loop, s2 = slipping.loop, slipping.initial_state(0.0, 0.0, 0.0)
    for _ in range(1000):
        _, s2 = slipping.step(s2, 0.3, 0.2, 0.005, loop)
    assert s2.odometry.ticks_r == odo.ticks_r  # the encoders turn as before
    assert math.hypot(s2.plant.x, s2.plant.y) < 0.85 * math.hypot(s.plant.x, s.plant.y)
