"""`afvsc probe` against `afvsc emulate-robot` running a known firmware, over a pty, then
`afvsc identify` on the probe's run folder: the fit recovers what the emulator runs."""

import pytest
import yaml
from robot_helpers import ROOT, emulator, run_afvsc

from afvsc_cli.config import load_experiment

# unlike both presets; the translation cap below the probe's 0.4 m/s steps so that it shows
KNOWN = {
    "preset": "amrisim",
    "reversal": "at_once",
    "snap": [0.0, 0.0],
    "max_v": 0.3,
    "max_omega": 1.3,
    "trans_accel": 0.45,
    "trans_decel": 0.9,
    "rot_accel": 2.2,
    "rot_decel": 3.1,
    "timing": {"phase": [0.0, 1.0], "phase_walk": 0.02, "late_window": 0.08},
}
KNOWN_DELAY = 2


@pytest.mark.slow
def test_probe_then_identify_recovers_the_emulated_firmware(tmp_path):
    """On the wall clock: the fit reads which cycle each command landed in."""
    data = yaml.safe_load((ROOT / "configs" / "eight-amrisim.yaml").read_text())
    data["realistic"]["firmware"] = KNOWN
    data["sampling"]["command_delay"] = KNOWN_DELAY
    data["robot_settings"] = {"max_v": 0.8, "max_omega": 1.5, "trans_accel": None,
                              "trans_decel": None, "rot_accel": None, "rot_decel": None}  # fmt: skip
    config = tmp_path / "known.yaml"
    config.write_text(yaml.safe_dump(data))
    # the parts that bound each parameter: a reversal, the rotation cap, translation steps
    schedule = "rotation-reversal,rotation-cap,translation-steps"
    with emulator(tmp_path / "e", "--pty", "--config", str(config), rate=1) as emu:
        r = run_afvsc("probe", config, "--port", emu.where, "--schedule", schedule,
                      "--out", tmp_path / "out", timeout=120, rate=1)  # fmt: skip
    assert r.returncode == 0, r.stderr
    (run,) = (tmp_path / "out").glob("*/probe/*")
    fitted = tmp_path / "fitted.yaml"
    r = run_afvsc("identify", run, "--preset", "amrisim", "--out", fitted, timeout=300)
    assert r.returncode == 0, r.stderr
    fw = load_experiment(fitted).realistic.firmware
    assert fw.reversal == KNOWN["reversal"]
    assert load_experiment(fitted).command_delay == KNOWN_DELAY
    for key in ("max_v", "max_omega", "trans_accel", "trans_decel", "rot_accel", "rot_decel"):
        assert getattr(fw, key) == pytest.approx(KNOWN[key], rel=0.05), (key, r.stdout)
