"""`afvsc report` with robot runs beside simulated ones: a real run-robot run against the
emulator, copies of simulated runs relabelled as robot runs in folders of any name, a
seeds-only sweep, and a probe folder (skipped)."""

import csv
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
REALISTIC = ROOT / "configs" / "eight-realistic.yaml"


def afvsc(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "afvsc_cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)  # fmt: skip


def as_robot_run(src: Path, dst: Path, scale: float) -> tuple[float, float]:
    """A simulated run copied as a robot run, its errors scaled (summary.json kept
    consistent with the CSV); its RMS."""
    shutil.copytree(src, dst)
    summary = json.loads((dst / "summary.json").read_text())
    with open(dst / "timeseries.csv") as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    data = np.array(rows[1:], dtype=float)
    for name in ("x_e", "y_e", "theta_e", "xy_e", "xy_e_true", "theta_e_true"):
        if name in head:
            data[:, head.index(name)] *= scale
    true = "xy_e_true" in head
    xy = float(np.sqrt(np.mean(data[:, head.index("xy_e_true" if true else "xy_e")] ** 2)))
    th = float(np.sqrt(np.mean(data[:, head.index("theta_e_true" if true else "theta_e")] ** 2)))
    np.savetxt(dst / "timeseries.csv", data, fmt="%.10g", delimiter=",", header=",".join(head), comments="")  # fmt: skip
    summary.update(plant="robot", rms_xy_e=xy, rms_theta_e=th)
    (dst / "summary.json").write_text(json.dumps(summary))
    return xy, th


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    sys.path.insert(0, str(ROOT / "tests" / "robot"))
    from robot_helpers import emulator

    base = tmp_path_factory.mktemp("results")
    assert afvsc("simulate", REALISTIC, "--duration", 4, "--out", base).returncode == 0
    r = afvsc("sweep", REALISTIC, "--seeds", 3, "--duration", 4, "--out", base)
    assert r.returncode == 0, r.stderr
    sim = base / "eight" / "realistic" / "afvsc"
    rms = [as_robot_run(sim, base / "lab" / f"day{k}" / "run", scale) for k, scale in enumerate((0.5, 1.0, 1.5, 2.0))]  # fmt: skip
    with emulator(base / "emu", "--tcp", "0", rate=1) as emu:  # afvsc(): the wall clock
        r = afvsc("run-robot", REALISTIC, "--controller", "vsc", "--port", emu.where,
                  "--duration", 4, "--out", base / "robot-vsc")  # fmt: skip
        assert r.returncode == 0, r.stderr
        time.sleep(0.2)
    probe = base / "eight" / "probe" / "p1"  # what `afvsc probe` writes: not a run to report
    probe.mkdir(parents=True)
    (probe / "summary.json").write_text(json.dumps({"source": "probe", "steps": 1}))
    (probe / "timeseries.csv").write_text("t,cmd_vel_mm_s\n0,0\n")
    out = base / "report"
    r = afvsc("report", base, "--out", out)
    return base, out, r, rms


def test_the_report_pairs_robot_and_model_runs(report):
    base, out, r, rms = report
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""  # the probe folder is skipped, not refused
    assert "the model beside the robot" in r.stdout
    folder = out / "eight" / "model-vs-robot"
    with open(folder / "rms.csv") as fh:
        rows = {(row["controller"], row["metric"]): row for row in csv.DictReader(fh)}
    assert set(rows) == {(c, m) for c in ("vsc", "afvsc") for m in ("rms_xy_e", "rms_theta_e")}
    af = rows[("afvsc", "rms_xy_e")]
    sim = json.loads((base / "eight" / "realistic" / "afvsc" / "summary.json").read_text())
    sweep = next((base / "eight" / "sweep").glob("*/sweep.csv"))
    with open(sweep) as fh:
        seeds = [float(row["rms_xy_e"]) for row in csv.DictReader(fh) if row["controller"] == "afvsc"]  # fmt: skip
    model = [sim["rms_xy_e"], *seeds]
    robot = [xy for xy, _ in rms]
    assert int(af["model_n"]) == 4 and int(af["robot_n"]) == 4
    assert float(af["model_median"]) == pytest.approx(np.median(model), rel=1e-9)
    assert float(af["robot_median"]) == pytest.approx(np.median(robot), rel=1e-9)
    assert float(af["robot_p10"]) == pytest.approx(np.percentile(robot, 10), rel=1e-9)
    assert float(af["ratio_robot_model"]) == pytest.approx(np.median(robot) / np.median(model), rel=1e-9)  # fmt: skip
    vsc = rows[("vsc", "rms_xy_e")]
    real = json.loads(next((base / "robot-vsc").rglob("summary.json")).read_text())
    assert int(vsc["robot_n"]) == 1 and float(vsc["robot_median"]) == pytest.approx(real["rms_xy_e"])  # fmt: skip
    for controller in ("vsc", "afvsc"):
        for topic in ("path", "errors", "velocities"):
            png = folder / controller / f"{topic}.png"
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    index = (out / "index.md").read_text()
    assert "## eight: the model beside the robot" in index
    assert "eight/model-vs-robot/afvsc/errors.png" in index


def test_robot_runs_are_not_mixed_into_the_simulated_group(report):
    _, out, _, _ = report
    with open(out / "eight" / "realistic" / "rms.csv") as fh:
        simulated = [row["run_folder"] for row in csv.DictReader(fh)]
    assert simulated == ["eight/realistic/vsc", "eight/realistic/afvsc"]
    with open(out / "eight" / "realistic-robot" / "rms.csv") as fh:
        robot = [row["run_folder"] for row in csv.DictReader(fh)]
    assert len(robot) == 5 and all(not f.startswith("eight/realistic/") for f in robot)
