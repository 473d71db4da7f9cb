import hashlib
import io
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from afvsc_cli.config import KinematicPlant, load_experiment
from afvsc_cli.errors import ConfigError
from afvsc_cli.sim.run_folders import CSV_FORMAT
from afvsc_cli.sim.simulator import COLUMNS, REALISTIC_COLUMNS, _simulate, simulate

ROOT = Path(__file__).resolve().parents[2]

# Full CSV text (header and every row, as timeseries.csv is written) of 5 s ideal runs with
# configs/eight.yaml, recorded before the realistic scenario and the control period existed.
IDEAL_5S_SHA256 = {
    ("vsc", "dynamic"): "4c2676f5a2044fa47793b2783f4effd67dcd40002aa9a024fc1926896bd30bcc",
    ("vsc", "kinematic"): "a32723be07df64b702b33c3b7eff6497934dc1a1a4ad9845b184b8af0a7f44a7",
    ("afvsc", "dynamic"): "2911f06888fe288e102df05c6d8659455af31e9cb508bb5846d3749f5408c34a",
    ("afvsc", "kinematic"): "519ffd79abd4cbc5d32c0ac7b93c2063a44ad1223f8f0fef6530899430670ac1",
}


def _round(x):  # halves away from zero, as the client sends them
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


def csv_sha256(result):
    buf = io.StringIO()
    np.savetxt(buf, result.data, fmt=CSV_FORMAT, delimiter=",", header=",".join(result.columns),
               comments="")  # fmt: skip
    return hashlib.sha256(buf.getvalue().encode()).hexdigest()


@pytest.fixture(scope="module")
def realistic():
    return load_experiment(ROOT / "configs" / "eight-realistic.yaml")


@pytest.fixture(scope="module")
def runs(realistic):
    return {name: simulate(realistic.for_controller(name)) for name in ("vsc", "afvsc")}


@pytest.mark.parametrize(("name", "plant"), sorted(IDEAL_5S_SHA256))
def test_ideal_scenario_stays_bit_identical(eight, name, plant):
    exp = eight.for_controller(name, 5.0)
    if plant == "kinematic":
        exp = exp.model_copy(update={"plant": KinematicPlant()})
    for general in (False, True):  # the ideal fast loop and the general loop agree
        assert csv_sha256(_simulate(exp, general)) == IDEAL_5S_SHA256[(name, plant)]


def test_eight_realistic_yaml_is_the_amrisim_powerbot(realistic):
    assert realistic.scenario == "realistic"
    assert realistic.control_period == 0.1 and realistic.command_delay == 1
    assert realistic.substeps == 20 and realistic.control_steps == 500
    fw = realistic.realistic.firmware
    assert (fw.max_v, fw.max_omega, fw.trans_accel, fw.trans_decel) == (2.0, 1.74, 0.3, 0.6)
    assert fw.velocity_loop.saturate_torque and fw.odometry.quantise
    assert fw.odometry.angle_unit == pytest.approx(2 * math.pi / 4096)


def test_rows_are_packet_cycles_with_true_pose_columns(runs):
    r = runs["vsc"]
    assert (
        r.columns[: len(COLUMNS)] == COLUMNS
        and r.columns[-len(REALISTIC_COLUMNS) :] == REALISTIC_COLUMNS
    )
    assert "tau_r" in r.columns
    np.testing.assert_allclose(np.diff(r.column("t")), 0.1, atol=1e-12)
    s = r.summary()
    assert (
        s["steps"] == 500
        and s["integration_steps"] == 10000
        and s["duration"] == pytest.approx(50.0)
    )
    assert s["rms_xy_e"] == pytest.approx(np.sqrt(np.mean(r.column("xy_e_true") ** 2)))
    assert s["rms_xy_e_odometric"] == pytest.approx(np.sqrt(np.mean(r.column("xy_e") ** 2)))
    # without slip or drift odometry only quantises: it stays within millimetres of the truth
    assert np.abs(r.column("x") - r.column("x_true")).max() < 0.005
    assert np.abs(r.column("theta") - r.column("theta_true")).max() < 0.01


def test_controller_sees_odometry_in_sip_units(runs):
    r = runs["vsc"]
    unit, angle = 0.0005813, 2 * math.pi / 4096
    for col, q in (("x", unit), ("y", unit), ("theta", angle)):
        n = r.column(col) / q
        np.testing.assert_allclose(n, np.round(n), atol=1e-6)
    assert np.any(r.column("x") != r.column("x_true"))


def test_commands_arrive_as_integers_within_the_limits_one_cycle_late(runs):
    for r in runs.values():
        vel, rvel = r.column("vel_cmd"), r.column("rvel_cmd")
        assert np.all(vel == np.round(vel)) and np.all(rvel == np.round(rvel))
        assert np.abs(vel).max() <= 2000 and np.abs(rvel).max() <= 99
        assert vel[0] == 0.0 and rvel[0] == 0.0  # nothing has arrived at t = 0
        sent_v = np.clip(_round(r.column("v_c")[:-1] * 1000), -2000, 2000)
        sent_w = np.clip(_round(np.degrees(r.column("omega_c")[:-1])), -99, 99)
        np.testing.assert_array_equal(vel[1:], sent_v)
        np.testing.assert_array_equal(rvel[1:], sent_w)


def test_vsc_tracks_the_eight_with_larger_rms_than_ideal(runs, eight):
    r = runs["vsc"]
    tail = r.column("t") >= 20.0
    assert np.abs(r.column("xy_e_true")[tail]).max() < 0.3
    assert np.abs(r.column("theta_e_true")[tail]).max() < 0.4
    ideal = simulate(eight.for_controller("vsc")).summary()
    s = r.summary()
    assert ideal["rms_xy_e"] < s["rms_xy_e"] < 0.2
    assert ideal["rms_theta_e"] < s["rms_theta_e"] < 0.2


def test_afvsc_as_published_loses_the_eight_in_the_realistic_scenario(runs):
    # A finding, not the paper's Table 5: (35) winds up under the ramps, limits and delay
    # (docs/windup.md); VSC's run above is fine.
    r = runs["afvsc"]
    beta = r.data[:, [i for i, c in enumerate(r.columns) if c.startswith("beta")]]
    assert r.summary()["rms_xy_e"] > 0.5 and np.abs(beta).max() > 10.0


def test_from_the_reference_pose_both_track_and_vsc_chatters_far_more(realistic):
    exp = realistic.model_copy(update={"trajectory": realistic.trajectory.model_copy(
        update={"initial_error": (0.0, 0.0, 0.0)})})  # fmt: skip
    vsc = simulate(exp.for_controller("vsc")).summary()
    afvsc = simulate(exp.for_controller("afvsc")).summary()
    assert vsc["rms_xy_e"] < 0.1 and afvsc["rms_xy_e"] < 0.1
    assert vsc["chattering_omega"] > 4 * afvsc["chattering_omega"]  # executed velocities
    assert vsc["chattering_v"] > 2 * afvsc["chattering_v"]


def test_feedback_true_pose_and_no_quantisation(realistic):
    exp = realistic.model_copy(update={"realistic": realistic.realistic.model_copy(
        update={"feedback": "true_pose", "quantise_commands": False})})  # fmt: skip
    r = simulate(exp.for_controller("vsc", 5.0))
    np.testing.assert_array_equal(r.column("x"), r.column("x_true"))
    assert np.any(r.column("vel_cmd") != np.round(r.column("vel_cmd")))


def test_simulate_command_writes_the_realistic_runs(tmp_path):
    cfg = ROOT / "configs" / "eight-realistic.yaml"
    r = subprocess.run([sys.executable, "-m", "afvsc_cli", "simulate", str(cfg), "--out", str(tmp_path),
                        "--duration", "10"], capture_output=True, text=True, timeout=120)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "Table 5" in r.stdout and "realistic" in r.stdout
    run = tmp_path / "eight" / "realistic" / "vsc"
    summary = json.loads((run / "summary.json").read_text())
    assert summary["plant"] == "firmware" and summary["steps"] == 100
    header = (run / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[: len(COLUMNS)] == list(COLUMNS) and header[-2:] == ["vel_cmd", "rvel_cmd"]
    again = simulate(load_experiment(run / "config.yaml"))  # config.yaml reruns the same run
    assert csv_sha256(again) == hashlib.sha256((run / "timeseries.csv").read_bytes()).hexdigest()


def test_realistic_control_period_must_divide_the_run(tmp_path):
    text = (ROOT / "configs" / "eight-realistic.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("  control_period: 0.1 ", "  control_period: 0.007 ", 1))
    with pytest.raises(
        ConfigError, match=r"sampling: control_period 0.007 s must be a whole number of dt"
    ):
        load_experiment(bad)
