"""`afvsc simulate X.yaml` and `afvsc run-robot X.yaml` against `afvsc emulate-robot --config
X.yaml` run one experiment: the emulator is the same firmware model with the same timing
(drawn from disturbances.seed), and run-robot sends what robot_settings says."""

import json
import subprocess

import pytest
from robot_helpers import ROOT, afvsc_cmd, clock_env, emulator, run_afvsc

CONFIG = ROOT / "configs" / "eight-amrisim.yaml"
SECONDS = 10


@pytest.mark.slow
@pytest.mark.parametrize("config", [CONFIG, ROOT / "configs" / "eight-amrisim-fast.yaml"])
def test_simulate_and_run_robot_agree(tmp_path, config):
    name = config.stem
    with (
        emulator(tmp_path / "p", "--pty", "--config", str(config), rate=1) as a,
        emulator(tmp_path / "t", "--tcp", "0", "--config", str(config), rate=1) as b,
    ):
        procs = [
            subprocess.Popen(
                afvsc_cmd(
                    "run-robot",
                    config,
                    "--port",
                    emu.where,
                    "--controller",
                    ctrl,
                    "--duration",
                    SECONDS,
                    "--out",
                    tmp_path / "robot",
                ),
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                env=clock_env(1),  # the wall clock: cycle for cycle as simulate
            )  # fmt: skip
            for emu, ctrl in ((a, "vsc"), (b, "afvsc"))
        ]
        ended = {}
        for p, ctrl in zip(procs, ("vsc", "afvsc"), strict=True):
            out, err = p.communicate(timeout=60)
            assert p.returncode in (0, 1), err  # 1: the run ended at a bound
            ended[ctrl] = p.returncode
        lines = a.lines()
    r = run_afvsc("simulate", config, "--duration", SECONDS, "--out", tmp_path / "sim")
    assert r.returncode == 0, r.stderr
    for ctrl in ("vsc", "afvsc"):
        (robot_run,) = (tmp_path / "robot" / name / "robot" / ctrl).iterdir()  # time-stamped
        robot = json.loads((robot_run / "summary.json").read_text())
        sim_run = tmp_path / "sim" / name / "realistic" / ctrl
        sim = json.loads((sim_run / "summary.json").read_text())
        # a lap lost on the robot is lost in the model too, at the same bound and row
        assert robot["status"] == sim["status"] == ("aborted" if ended[ctrl] else "completed")
        assert robot.get("bound") == sim.get("bound")
        assert robot["steps"] == sim["steps"] <= SECONDS * 10
        for metric in ("rms_xy_e", "rms_theta_e"):
            assert robot[metric] == pytest.approx(sim[metric], abs=1e-3), (ctrl, metric)
    sent = [x for x in lines if x.startswith(("SETA", "SETRA"))]
    if name == "eight-amrisim":
        assert sent == []  # the robot keeps its own ramps
    else:
        assert sent == ["SETA 1000", "SETA -1000", "SETRA 286", "SETRA -286"]
