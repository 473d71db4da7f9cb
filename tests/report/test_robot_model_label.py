"""The report names the robot a group ran on, unless it is the paper's PowerBot."""

from pathlib import Path

import numpy as np

from afvsc_cli.report.runs import Run, run_robot_model
from afvsc_cli.report.tables import Group


def _run(model: str) -> Run:
    nan = float("nan")
    return Run(Path("r"), "r", {}, ("t",), np.zeros((1, 1)), "eight", "realistic", "vsc", "vsc",
               "eight", "completed", nan, nan, nan, nan, 1.0, robot_model=model)  # fmt: skip


def test_the_model_comes_from_the_robots_answer_else_the_config(tmp_path):
    (tmp_path / "config.yaml").write_text("robot: {model: p3at}\n")
    assert run_robot_model(tmp_path, {}) == "p3at"
    assert run_robot_model(tmp_path, {"conversion_model": "p3dx-sh"}) == "p3dx-sh"
    assert run_robot_model(tmp_path / "none", {}) == "powerbot"


def test_group_titles_name_any_robot_but_the_powerbot():
    assert Group("eight", "realistic", [_run("powerbot")]).title == "eight / realistic"
    title = Group("eight", "realistic", [_run("p3dx"), _run("powerbot")], robot=True).title
    assert title == "eight / realistic / p3dx / robot runs"
