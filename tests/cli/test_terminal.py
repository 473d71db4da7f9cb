"""Output written for people: whole names through a pipe, labels of robot runs, round times."""

import os
import subprocess
import sys
from pathlib import Path

from afvsc_cli.sim.run_folders import rounded_times, run_label

ROOT = Path(__file__).resolve().parents[2]


def afvsc(*args, columns="40"):
    env = {**os.environ, "COLUMNS": columns}
    return subprocess.run([sys.executable, "-m", "afvsc_cli", *map(str, args)],
                          capture_output=True, text=True, timeout=120, env=env)  # fmt: skip


def test_a_piped_table_keeps_every_name_and_path_whole(tmp_path):
    r = afvsc("simulate", ROOT / "configs" / "eight-windup.yaml", "--duration", "0.2",
              "--out", tmp_path / ("deep-" * 12))  # fmt: skip
    assert r.returncode == 0, r.stderr
    rows = [line for line in r.stdout.splitlines() if line.startswith("│")]
    names = [row.split("│")[1].strip() for row in rows]
    assert names == ["vsc", "afvsc", "afvsc_leakage", "afvsc_projection",
                     "afvsc_conditional", "afvsc_dead_zone"]  # fmt: skip
    assert "…" not in r.stdout
    run = tmp_path / ("deep-" * 12) / "eight-windup" / "realistic" / "afvsc_conditional"
    assert f"afvsc_conditional: {run}" in r.stdout.splitlines()


def test_robot_runs_are_labelled_by_controller_and_time():
    base = Path("results/eight")
    assert run_label("vsc", base / "robot" / "vsc" / "20261216T202740Z") == (
        "vsc, robot 2026-12-16 20:27:40Z"
    )
    assert run_label("vsc", base / "dry-run" / "vsc" / "20261216T202740Z-2") == (
        "vsc, dry run 2026-12-16 20:27:40Z #2"
    )
    assert run_label("afvsc", base / "ideal" / "afvsc") == "afvsc"


def test_times_written_for_people_are_as_meant():
    summary = {"duration": 41 * 0.1, "dt": 0.005, "rms_xy_e": 0.1 + 0.2, "steps": 41,
               "rest_wait_s": 1.4769999999999999, "latency_p50_s": float("nan")}  # fmt: skip
    assert 41 * 0.1 == 4.1000000000000005
    out = rounded_times(summary)
    assert out["duration"] == 4.1 and out["rest_wait_s"] == 1.477 and out["dt"] == 0.005
    assert out["rms_xy_e"] == 0.1 + 0.2 and out["steps"] == 41  # metrics in full
    assert str(out["latency_p50_s"]) == "nan"


def test_probe_help_names_the_config_section_as_it_is():
    r = afvsc("probe", "--help", columns="200")
    assert "SETA/SETRA from robot_settings" in r.stdout and "from run_robot" not in r.stdout
