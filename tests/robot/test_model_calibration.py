"""Calibrating any model: `afvsc probe`'s schedule sent to an emulated robot of each family
(its own caps, ramps and SIP units from the model table), logged as the probe logs it, and
`afvsc identify`'s fit started away from the truth recovers the caps and ramps the emulator
runs. In-process and on the emulator's own simulated time: no wall clock."""

import csv
import shutil

import numpy as np
import pytest
from robot_helpers import ROOT, run_afvsc

from afvsc_cli.config import (
    Experiment,
    FirmwareTiming,
    dump_experiment,
    firmware_for,
    load_experiment,
)
from afvsc_cli.errors import ConfigError
from afvsc_cli.model.identification import fit_kinematic
from afvsc_cli.robot.emulator import SIP_PERIOD, EmulatedRobot
from afvsc_cli.robot.excitation import PARTS, excitation
from afvsc_cli.robot.probe import MAX_STEP_V, probe_limits
from afvsc_cli.robot.protocol import codec
from afvsc_cli.robot.protocol.parser import PacketParser
from afvsc_cli.robot.protocol.sip import decode_sip, model_factors
from afvsc_cli.robot.run_log import read_velocity_log

COLUMNS = ("t", "cmd_vel", "cmd_rvel", "x_mm", "y_mm", "th_rad", "lvel", "rvel")
KEYS = ("max_v", "max_omega", "trans_accel", "trans_decel", "rot_accel", "rot_decel")
START_FACTOR = 1.35  # the fit starts 35% away from every value it must find
SUBSTEPS = 4  # the kinematic drive moves once per cycle: a coarse physics step suffices
# every command in force one cycle after it is sent: the caps and ramps alone (the timing's
# fit has tests of its own)
ON_TIME = FirmwareTiming(phase=(0.5, 0.5), phase_walk=0.0, late_window=0.0, start_late=0.0)


def _send(robot, *packets):
    for raw in packets:
        for p in PacketParser().feed(raw):
            robot.handle(p)


def _probe(tmp_path, model):
    """The probe's whole schedule against the model's emulator (the amrisim preset on the model),
    written as a probe run folder with the model in its config.yaml."""
    factors = model_factors(model)
    firmware = firmware_for(model).model_copy(update={"timing": ON_TIME})
    robot = EmulatedRobot(factors, firmware=firmware, command_delay=1, seed=5, substeps=SUBSTEPS)
    _send(robot, codec.sync(0), codec.sync(1), codec.sync(2), codec.open_(), codec.seto(),
          codec.enable(True))  # fmt: skip
    exp = Experiment.model_validate(
        {"name": "probe", "robot": {"model": model}, "scenario": "realistic",
         "controllers": [{"name": "vsc", "kind": "vsc"}],
         "robot_settings": dict.fromkeys(("trans_accel", "trans_decel", "rot_accel", "rot_decel"))}
    )  # fmt: skip
    limits = probe_limits(exp, factors, {"rot_vel_top": robot.rvel_top})
    plan = excitation(PARTS, limits, 0, SIP_PERIOD)
    rows = []
    for k in range(plan.cycles):
        for _ in range(SUBSTEPS):
            robot.advance(SIP_PERIOD / SUBSTEPS)
        (packet,) = PacketParser().feed(robot.sip())
        robot.end_cycle()
        sip = decode_sip(packet.data)
        v, w, _ = plan.command(k)
        vel, rvel = round(1000 * v), round(w * 57.29577951308232)
        _send(robot, codec.vel(vel), codec.rvel(rvel))  # the reply to this SIP
        rows.append((k * SIP_PERIOD, vel, rvel, sip.x * factors.dist_conv,
                     sip.y * factors.dist_conv, sip.th * factors.angle_conv,
                     sip.left * factors.vel_conv, sip.right * factors.vel_conv))  # fmt: skip
    run = tmp_path / model
    run.mkdir()
    with open(run / "timeseries.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(COLUMNS)
        writer.writerows(rows)
    (run / "config.yaml").write_text(dump_experiment(exp))
    return run, robot.firmware.config


@pytest.mark.parametrize("model", ["powerbot", "p3dx", "p3at", "peoplebot-sh"])
def test_probe_and_identify_recover_each_models_caps_and_ramps(tmp_path, model):
    run, truth = _probe(tmp_path, model)
    log, config = read_velocity_log(run)
    assert log.half_wheel_separation == model_factors(model).half_wheel_separation
    assert truth.max_v == firmware_for(model).max_v  # the emulator runs the model's own
    start = truth.model_copy(update={k: START_FACTOR * getattr(truth, k) for k in KEYS})
    fit = fit_kinematic([log], start, 1)
    assert fit.improved
    for key in KEYS:
        if key == "max_v" and truth.max_v > MAX_STEP_V:
            # the probe's translation steps stay below this cap: nothing in the log bounds
            # it, and identify says so instead of claiming a value
            assert not fit.determined[key] and fit.fitted[key] == start.max_v
            continue
        assert fit.determined[key], key
        assert fit.fitted[key] == pytest.approx(getattr(truth, key), rel=0.05), key


def test_identify_model_reads_a_bare_csv_as_that_robot(tmp_path):
    """A probe CSV without its config.yaml: `--model p3dx` reads its wheel speeds with the
    P3-DX's wheel separation and starts from the P3-DX's caps and ramps; read as a PowerBot,
    its rotation is off by the ratio of the two separations."""
    run, truth = _probe(tmp_path, "p3dx")
    bare = tmp_path / "p3dx.csv"
    shutil.copy(run / "timeseries.csv", bare)
    as_run, _ = read_velocity_log(run)
    as_p3dx, config = read_velocity_log(bare, "p3dx")
    as_powerbot, _ = read_velocity_log(bare)
    assert config is None and np.array_equal(as_p3dx.omega, as_run.omega)
    ratio = model_factors("p3dx").diff_conv / model_factors("powerbot").diff_conv
    assert abs(ratio - 1) > 0.5
    np.testing.assert_allclose(as_p3dx.omega, ratio * as_powerbot.omega, rtol=1e-12)
    with pytest.raises(ConfigError, match=r"robot.model 'p3dx' \(its config.yaml\), not of --model powerbot"):  # fmt: skip
        read_velocity_log(run, "powerbot")

    r = run_afvsc("identify", bare, "--model", "p3dx", "--out", tmp_path / "fit.yaml")
    assert r.returncode == 0, r.stderr
    fitted = load_experiment(tmp_path / "fit.yaml")
    assert fitted.robot.model == "p3dx"
    assert fitted.robot.half_wheel_separation == model_factors("p3dx").half_wheel_separation
    fw = fitted.realistic.firmware
    for key in ("max_omega", "rot_accel", "rot_decel"):
        assert getattr(fw, key) == pytest.approx(getattr(truth, key), rel=0.05), key

    r = run_afvsc("identify", bare, "--model", "p3dz", "--out", tmp_path / "no.yaml")
    assert r.returncode == 2 and r.stderr.startswith("afvsc: --model: unknown robot model 'p3dz'")
    assert len(r.stderr.splitlines()) == 1 and not (tmp_path / "no.yaml").exists()
    r = run_afvsc("identify", bare, "--model", "p3dx", "--config", ROOT / "configs" / "eight.yaml", "--out", tmp_path / "no.yaml")  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert r.stderr == f"afvsc: --config {ROOT / 'configs' / 'eight.yaml'}: robot.model 'powerbot', not --model p3dx\n"  # fmt: skip
