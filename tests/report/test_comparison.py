"""The model beside the robot, pure parts: pairing, distributions, the table, the frames."""

import math
from pathlib import Path

import numpy as np
import pytest

from afvsc_cli.report.comparison import (
    SweepSample,
    band,
    comparison_table,
    distribution,
    in_frame,
    on_grid,
    pair_runs,
)
from afvsc_cli.report.runs import Run
from afvsc_cli.report.tables import group_runs
from afvsc_cli.sim.rows import COLUMNS


def run(controller="afvsc", robot=False, scenario="realistic", experiment="e", xy=0.1, th=0.2,
        rel=None, status="completed", data=None, duration=50.0, dry_run=False):  # fmt: skip
    summary = {"plant": "robot", "dry_run": dry_run} if robot else {"plant": "firmware"}
    return Run(
        path=Path("x"), rel=rel or f"{experiment}/{scenario}/{controller}", summary=summary,
        columns=COLUMNS, data=np.zeros((4, len(COLUMNS))) if data is None else data,
        experiment=experiment, scenario=scenario, controller=controller, kind=controller,
        trajectory="eight", status=status, rms_xy_e=xy, rms_theta_e=th, chattering_v_c=1.0,
        chattering_omega_c=1.0, duration=duration, label=controller,
    )  # fmt: skip


def test_pairing_goes_by_experiment_and_controller_not_by_folder():
    sim = run(rel="anywhere/1")
    ideal = run(scenario="ideal", rel="anywhere/2")
    other = run(experiment="f", rel="anywhere/3")
    robots = [run(robot=True, rel="lab/monday"), run(robot=True, rel="e/realistic/afvsc")]
    vsc_robot = run("vsc", robot=True, rel="lab/tuesday")  # no simulated VSC: nothing to pair
    (c,) = pair_runs([sim, ideal, other, *robots, vsc_robot])
    assert (c.experiment, c.controller) == ("e", "afvsc")
    assert c.model.runs == [sim]  # the realistic scenario's runs, where there are any
    assert c.robot.runs == robots
    (c,) = pair_runs([ideal, robots[0]])
    assert c.model.runs == [ideal]  # else every simulated run
    assert pair_runs([sim, ideal]) == []  # no robot run


def sample(folder, experiment, xy, th=None, duration=50.0, failed=()):
    th = th or xy
    rows = tuple({"duration": duration, "rms_xy_e": a, "rms_theta_e": b} for a, b in zip(xy, th))
    return SweepSample(folder, experiment, "afvsc", rows, tuple(failed))


def test_a_seeds_only_sweep_is_part_of_the_model():
    seeds = sample("e/sweep/s", "e", [0.3, 0.5], [1.0, 2.0], failed=[50.0])
    wrong = sample("f/sweep/s", "f", [9.0])
    (c,) = pair_runs([run(robot=True)], [seeds, wrong])
    assert c.model.runs == [] and c.model.values("rms_xy_e") == [0.3, 0.5]
    assert c.model.not_completed == 1 and "sweep e/sweep/s (2)" in c.model.describe()
    (c,) = pair_runs([run(xy=0.1), run(robot=True)], [seeds])
    assert c.model.values("rms_xy_e") == [0.1, 0.3, 0.5]


def test_only_runs_of_one_length_are_compared():
    lap = run(duration=50.0)
    short = run(duration=10.0, xy=5.0)
    seeds = sample("s", "e", [0.3], duration=50.0)
    robot = run(robot=True, duration=49.9)  # a cycle short, as run-robot logs it
    (c,) = pair_runs([lap, short, robot], [seeds, sample("t", "e", [7.0], duration=20.0)])
    assert c.duration == 49.9 and c.model.runs == [lap] and c.model.values("rms_xy_e") == [0.1, 0.3]
    assert pair_runs([short, robot]) == []  # a 10 s simulation says nothing of a 50 s lap
    two = pair_runs([lap, short, robot, run(robot=True, duration=10.0)])
    assert [(c.duration, c.model.runs) for c in two] == [(49.9, [lap]), (10.0, [short])]


def test_dry_runs_are_left_out_and_aborted_runs_counted():
    lost = run(robot=True, status="aborted", duration=12.3)
    dry = run(robot=True, dry_run=True)
    (c,) = pair_runs([run(), run(robot=True), lost, dry])
    assert c.robot.runs[1:] == [lost] and c.robot.not_completed == 1
    assert dry not in c.robot.runs
    assert pair_runs([run(), dry]) == []


def test_distribution_is_median_and_10_90_percent():
    d = distribution([float(v) for v in range(1, 11)])
    assert (d.n, d.median, d.low, d.high) == (10, 5.5, pytest.approx(1.9), pytest.approx(9.1))
    assert distribution([]) is None
    one = distribution([0.25])
    assert one.median == one.low == one.high == 0.25


def test_table_one_prediction_against_several_measurements():
    robots = [run(robot=True, xy=x, th=2 * x) for x in (0.1, 0.2, 0.3, 0.4, 0.5)]
    robots.append(run(robot=True, xy=7.0, status="aborted"))  # left out of the statistics
    (c,) = pair_runs([run(xy=0.1, th=0.2), *robots])
    t = comparison_table("e", [c])
    xy, th = t.cells
    assert xy[2:] == ("50.0", "xy_e", "1", "0.1000", "-", "5", "0.3000", "0.1400-0.4600", "3.00", "-")  # fmt: skip
    assert th[8] == "0.6000" and th[10] == "3.00"
    raw = dict(zip(t.csv_headers, t.raw[0]))
    assert float(raw["ratio_robot_model"]) == pytest.approx(3.0)
    assert raw["robot_not_completed"] == "1" and raw["robot_in_model_p10_p90"] == ""


def test_table_distribution_against_distribution():
    values = [0.1 * k for k in range(1, 11)]  # the model's 10-90%: 0.19-0.91
    robots = [run(robot=True, xy=x, th=x) for x in (0.05, 0.5, 0.95)]
    (c,) = pair_runs(robots, [sample("s", "e", values)])
    xy = comparison_table("e", [c]).cells[0]
    assert xy[4:7] == ("10", "0.5500", "0.1900-0.9100")
    assert xy[10] == f"{0.5 / 0.55:.2f}" and xy[11] == "1 of 3"


def test_robot_runs_have_groups_of_their_own():
    groups = group_runs([run(), run(robot=True), run(robot=True, rel="b")])
    assert [(g.scenario, g.robot, len(g.runs)) for g in groups] == [("realistic", False, 1), ("realistic", True, 2)]  # fmt: skip
    assert groups[1].folder == "e/realistic-robot" and groups[1].title.endswith("robot runs")


def path_run(t, x_r, y_r, theta_r, x, y):
    data = np.zeros((len(t), len(COLUMNS)))
    for name, values in (("t", t), ("x_r", x_r), ("y_r", y_r), ("theta_r", theta_r), ("x", x), ("y", y)):  # fmt: skip
        data[:, COLUMNS.index(name)] = values
    return run(data=data)


def test_a_robot_path_is_moved_onto_the_models_reference():
    t = np.linspace(0, 5, 51)
    xr, yr, thr = np.cos(t), np.sin(t), t + math.pi / 2  # a circle
    model = path_run(t, xr, yr, thr, xr + 0.1, yr)
    # the same reference and robot path, rotated by 1 rad and shifted, as run-robot places it
    c, s = math.cos(1.0), math.sin(1.0)
    rot = lambda x, y: (c * x - s * y + 3.0, s * x + c * y - 2.0)  # noqa: E731
    robot = path_run(t, *rot(xr, yr), thr + 1.0, *rot(xr + 0.1, yr))
    anchor = (1.0, 0.0, math.pi / 2)
    x, y = in_frame(robot, anchor)
    assert np.allclose(x, xr + 0.1) and np.allclose(y, yr)
    x, y = in_frame(model, anchor)
    assert np.allclose(x, xr + 0.1) and np.allclose(y, yr)


def test_bands_cover_only_the_runs_that_reach_a_time():
    grid = np.arange(0.0, 1.01, 0.1)
    t_long, t_short = np.linspace(0, 1, 11), np.linspace(0, 0.5, 6)
    long = path_run(t_long, 0, 0, 0, 0, 0)
    short = path_run(t_short, 0, 0, 0, 0, 0)
    a = on_grid(long, 2 * t_long, grid)
    b = on_grid(short, np.zeros(6), grid)
    assert np.isnan(b[-1]) and b[0] == 0.0
    med, lo, hi = band([a, b])
    assert med[-1] == pytest.approx(2.0) and med[2] == pytest.approx(0.2)  # 0.4 and 0 halved
    assert lo[2] == pytest.approx(0.04) and hi[2] == pytest.approx(0.36)
