import hashlib
import math
from pathlib import Path

import numpy as np
import pytest

from afvsc_cli.config import Disturbances, Experiment, Firmware, Robot, TorqueNoise, load_experiment
from afvsc_cli.errors import ConfigError
from afvsc_cli.model.disturbances import band_limited_noise, step_disturbances, torque_series
from afvsc_cli.model.firmware import SimulatedFirmware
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


# out.v, out.omega, tau_r, tau_l, x, y, theta, v_set, omega_set at steps 399, 799, ... of
# the drive below, recorded before payload, disturbances, slip and odometry existed (then
# pinned by a SHA-256 of the whole drive; compared here at a tolerance instead, so that
# another CPU's last digits do not fail it)
FIRMWARE_DRIVE = {
    399: (0.2854989017019491, -0.7487161162399685, -5.966700919102558, 7.191818027793002, 0.14510313828693014, -0.04946051641244428, 1.1777657528052448, 0.2878790482635448, -0.7830000000000007),
    799: (0.08721754059651667, -0.09680703211870643, 2.941427276578538, -10.207920262494753, 0.4665276451441115, -0.013824708168018838, -1.2335922562510615, 0.07931623912068364, -0.0643460982623439),
    1199: (-0.15794089068094877, 0.8184961165526845, -8.986019730525138, 4.142326708960433, 0.4444027455752504, -0.060773739398461334, 1.026639902310334, -0.16392250318799992, 0.7902094548705093),
    1599: (-0.1802582639835057, -1.5374125179773148, 11.09866272572233, -2.0050227148488124, 0.13032284693087712, -0.3801350964760268, -0.554697881112698, -0.1709184216259117, -1.5138000000000018),
    1999: (0.011602777632574635, 1.7316678571856297, 2.4070337114011955, 2.3639690242784597, 0.06913984178457576, -0.29049202699994525, -0.17041279491346012, 0.016985346228420836, 1.74),
    2399: (0.22850410811675823, -1.2045132026756105, -11.368337052611016, 1.8015348753838887, 0.2987279087417048, 0.0773216020773086, 0.7983322024168245, 0.2190280368513976, -1.2410536555690752),
    2799: (0.004706103866460149, 0.4808668737165847, 3.0629718037491585, -10.095742020294024, 0.44087963291589916, 0.08691483416782116, -1.167199013567086, -0.0029719631486025432, 0.5151894921272259),
    3199: (-0.2863502688978315, 0.24019831225333663, -4.956544488761039, 8.187456915422578, 0.22282435802826028, -0.09714848856997567, 1.2016338836280296, -0.283905797813261, 0.2088000000000041),
    3599: (-0.03463768282794558, -0.9610913701774314, 11.258804531609332, -1.8658098694299925, 0.018436650683296432, -0.2949853646870647, -0.9713849475539947, -0.024405797813260754, -0.9335465050937672),
    3999: (0.2909753228338565, 1.6808234212117603, -4.29060347704286, 8.33106216594778, 0.1714975018506108, -0.3223249460350824, 0.40481824013872314, 0.29645031490546114, 1.6594114751837257),
}  # fmt: skip


def _firmware_drive():
    """20 s of a command that switches every 37 steps, from pose (0.1, -0.2, 0.3), on the
    firmware of then: today's physical drive with its rotation at 1.74 rad/s."""
    old = {"max_omega": 1.74, "rot_accel": 1.74, "rot_decel": 1.74}
    fw = SimulatedFirmware(Robot(), Firmware(preset="powerbot", **old))
    loop, s, steps = fw.loop, fw.initial_state(0.1, -0.2, 0.3), []
    for k in range(4000):
        t = k * 0.005
        v = 0.8 * math.sin(0.7 * t) + (0.5 if k % 37 < 18 else -0.5)
        out, nxt = fw.step(s, v, 2.5 * math.cos(1.3 * t), 0.005, loop)
        steps.append((s, v, out, nxt))
        s = nxt
    return fw.config, steps


def test_firmware_default_behaviour_is_unchanged():
    _, steps = _firmware_drive()
    for k, expected in FIRMWARE_DRIVE.items():
        _, _, out, s = steps[k]
        p = s.plant
        got = (out.v, out.omega, *out.extra, p.x, p.y, p.theta, s.v_set, s.omega_set)
        assert got == pytest.approx(expected, rel=1e-9, abs=1e-12), k


def test_firmware_drive_keeps_its_invariants():
    """The same drive against what the firmware promises, whatever the digits: set-points
    within the caps and moved by at most the ramp per step, torques within the motors',
    the pose integrated by forward Euler from the velocities the step reports."""
    c, steps = _firmware_drive()
    dt, tau_max = 0.005, Robot().max_wheel_torque
    for s, v_cmd, out, nxt in steps:
        target = min(max(v_cmd, -c.max_v), c.max_v)
        dv = nxt.v_set - s.v_set
        assert abs(nxt.v_set) <= c.max_v and abs(nxt.omega_set) <= c.max_omega
        assert abs(dv) <= max(c.trans_accel, c.trans_decel) * dt + 1e-12
        assert abs(nxt.omega_set - s.omega_set) <= max(c.rot_accel, c.rot_decel) * dt + 1e-12
        if abs(target - s.v_set) <= c.trans_accel * dt * (1 - 1e-9):
            assert nxt.v_set == pytest.approx(target, abs=1e-15)  # reached within the step
        elif s.v_set * target >= 0 and abs(target) > abs(s.v_set):  # speeding up
            assert abs(dv) == pytest.approx(c.trans_accel * dt, rel=1e-9)
        assert max(map(abs, out.extra)) <= tau_max * (1 + 1e-12)
        p0, p1 = s.plant, nxt.plant
        assert out.v == p0.v and out.omega == p0.omega
        assert p1.x - p0.x == pytest.approx(dt * p0.v * math.cos(p0.theta), abs=1e-15)
        assert p1.y - p0.y == pytest.approx(dt * p0.v * math.sin(p0.theta), abs=1e-15)
        assert p1.theta - p0.theta == pytest.approx(dt * p0.omega, abs=1e-15)


def test_firmware_odometry_counts_whole_ticks_and_follows_the_wheels():
    fw = SimulatedFirmware(Robot(), Firmware(preset="powerbot"))
    loop, s = fw.loop, fw.initial_state(0.0, 0.0, 0.0)
    for _ in range(1000):  # 5 s of a gentle curve
        _, s = fw.step(s, 0.3, 0.2, 0.005, loop)
    odo = s.odometry
    assert odo.ticks_r == math.floor(odo.travel_r / 0.0005813)
    x, y, th = fw.odometry_pose(s)
    assert math.hypot(x - s.plant.x, y - s.plant.y) < 0.003 and abs(th - s.plant.theta) < 0.005
    slipping = SimulatedFirmware(
        Robot(), Firmware(preset="powerbot"), Disturbances(slip=(0.2, 0.2))
    )
    loop, s2 = slipping.loop, slipping.initial_state(0.0, 0.0, 0.0)
    for _ in range(1000):
        _, s2 = slipping.step(s2, 0.3, 0.2, 0.005, loop)
    assert s2.odometry.ticks_r == odo.ticks_r  # the encoders turn as before
    assert math.hypot(s2.plant.x, s2.plant.y) < 0.85 * math.hypot(s.plant.x, s.plant.y)
