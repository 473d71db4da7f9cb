import numpy as np
import pytest

from afvsc_cli.config import DynamicPlant, KinematicPlant, Sampling
from afvsc_cli.errors import SimulationError
from afvsc_cli.model.plant import Dynamic, PlantState
from afvsc_cli.sim.simulator import simulate


def _run(exp, name, **update):
    return simulate(exp.for_controller(name).model_copy(update=update))


def test_lyapunov_function_decreases_through_reaching_phase_then_stays_small(eight):
    r = _run(eight, "vsc", plant=KinematicPlant())
    v = 0.5 * (r.column("sigma1") ** 2 + r.column("sigma2") ** 2)  # (20)
    reached = int(np.argmax(v < 1e-4))
    assert 0 < reached < len(v) // 5
    assert np.all(np.diff(v[: reached + 1]) < 0)  # (21): V_dot < 0 while reaching
    assert v[reached:].max() < 1e-4


@pytest.mark.parametrize("plant", [KinematicPlant(), DynamicPlant()])
@pytest.mark.parametrize("name", ["vsc", "afvsc"])
def test_both_controllers_track_the_eight(eight, name, plant):
    r = _run(eight, name, plant=plant)
    tail = r.column("t") >= 40.0
    assert np.abs(r.column("xy_e")[tail]).max() < 0.02
    assert np.abs(r.column("theta_e")[tail]).max() < 0.02
    assert r.summary()["rms_xy_e"] < 0.1


def test_vsc_chatters_at_least_100_times_more_than_afvsc(eight):
    vsc = _run(eight, "vsc").summary()["chattering_omega_c"]
    afvsc = _run(eight, "afvsc").summary()["chattering_omega_c"]
    assert vsc >= 100 * afvsc


def test_first_row_is_the_configured_initial_error(eight):
    r = _run(eight, "afvsc")
    np.testing.assert_allclose(r.data[0, [r.columns.index(c) for c in ("x_e", "y_e", "theta_e")]],
                               [0.15, 0.2, np.pi / 6], atol=1e-12)  # fmt: skip
    assert r.column("t")[1] == pytest.approx(0.005) and len(r.data) == 10000


def test_afvsc_consequents_start_at_zero_and_adapt(eight):
    r = _run(eight, "afvsc")
    beta = r.data[:, [r.columns.index(f"beta2_{m}") for m in range(1, 8)]]
    assert np.all(beta[0] == 0.0) and np.abs(beta[-1]).max() > 0.01


def test_kinematic_plant_executes_the_command(eight):
    r = _run(eight, "vsc", plant=KinematicPlant())
    assert np.all(r.column("v_e") == 0.0) and np.all(r.column("omega_e") == 0.0)


def test_pd_acceleration_loop_tracks_a_step_and_torque_reading_lags(eight):
    states = {}
    for mode in ("acceleration", "torque"):
        plant = Dynamic(eight.robot, DynamicPlant(pd_output=mode))
        s = PlantState(0.0, 0.0, 0.0)
        for _ in range(400):  # 2 s at 5 ms
            _, s = plant.step(s, 0.3, 0.5, 0.005)
        states[mode] = s
    assert states["acceleration"].v == pytest.approx(0.3, abs=1e-3)
    assert states["acceleration"].omega == pytest.approx(0.5, abs=1e-3)
    assert states["torque"].v < 0.2  # body force kp*v_e on 120 kg: seconds of lag


def test_singularity_of_18_stops_the_run_naming_time_and_state(eight):
    exp = eight.for_controller("vsc").model_copy(
        update={"trajectory": eight.trajectory.model_copy(update={"initial_error": (-1.0 / 6.0, 0.1, 0.0)}),
                "sampling": Sampling(dt=0.005, duration=1.0)})  # fmt: skip
    with pytest.raises(SimulationError, match=r"t=0\.0000 s.*singular"):
        simulate(exp)


def test_divergence_is_reported_not_written(eight):
    plant = DynamicPlant(kp_v=1e6, kp_omega=1e6)  # Euler-unstable PD at 5 ms
    with pytest.raises(SimulationError, match="not finite|singular"):
        _run(eight, "vsc", plant=plant)
