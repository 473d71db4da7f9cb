from pathlib import Path

import numpy as np
import pytest

from afvsc_cli.config import Sampling, load_experiment
from afvsc_cli.control.registry import build_controller
from afvsc_cli.robot.control_loop import columns_for
from afvsc_cli.sim.batch import batch_key, simulate_batch
from afvsc_cli.sim.loop import Bounds, Grid
from afvsc_cli.sim.rows import COLUMNS, row_period, tracking_columns
from afvsc_cli.sim.simulator import simulate

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.mark.parametrize("config", sorted(p.name for p in CONFIGS.glob("*.yaml")))
def test_every_controller_of_every_config_writes_rows_of_one_schema(config):
    exp = load_experiment(CONFIGS / config)
    for c in exp.controllers:
        run = exp.for_controller(c.name, 0.5)
        r = simulate(run)
        ctrl = build_controller(c, run.command_limits)
        assert r.columns[: len(tracking_columns(ctrl))] == COLUMNS + ctrl.extra_columns
        assert r.data.shape == (run.control_steps, len(r.columns))
        assert columns_for(run)[: len(tracking_columns(ctrl))] == tracking_columns(ctrl)
        # one row spans the control period: t advances by it, summary.json says it
        np.testing.assert_allclose(np.diff(r.column("t")), row_period(run), rtol=1e-12)
        assert r.summary()["control_period"] == row_period(run)


def test_every_setting_the_loop_reads_splits_batches(eight):
    """What the loop reads of an experiment besides its models is its Grid, and the batch
    key holds it: runs that differ in any of it never share a batch."""
    real = load_experiment(CONFIGS / "eight-realistic.yaml").for_controller("vsc", 1.0)
    ideal = eight.for_controller("vsc", 1.0)
    s = ideal.sampling
    variants = [
        ideal,
        ideal.model_copy(update={"sampling": Sampling(dt=0.004, duration=1.0)}),
        ideal.model_copy(update={"sampling": s.model_copy(update={"control_period": 0.01})}),
        ideal.model_copy(update={"sampling": s.model_copy(update={"command_delay": 1})}),
        real,
        real.model_copy(update={"realistic": real.realistic.model_copy(update={"feedback": "true_pose"})}),
    ]  # fmt: skip
    grids = {Grid.of(e) for e in variants}
    assert len(grids) == len(variants)
    assert len({batch_key(e) for e in variants}) == len(variants)


def test_batch_of_one_run_is_the_single_run_with_delay_and_substeps(eight):
    """The one loop on arrays and on floats: the ideal scenario with a command delay and
    several integration steps per control period, row by row."""
    s = eight.sampling.model_copy(
        update={"duration": 5.0, "control_period": 0.02, "command_delay": 2}
    )
    run = eight.for_controller("afvsc").model_copy(update={"sampling": s})
    single = simulate(run)
    batch = simulate_batch([run], keep_series=True).result(0)
    assert batch.columns == single.columns and run.substeps == 4
    np.testing.assert_allclose(batch.data, single.data, rtol=0, atol=1e-9)
    assert (single.column("v_c")[:2] != 0).all() and (single.column("v")[:2] == 0).all()


def test_bounds_end_a_run_above_the_position_error_on_floats_and_arrays(eight):
    b = Bounds.of(eight.run_robot)
    limit = eight.run_robot.max_position_error
    assert not b.exceeded(limit) and b.exceeded(limit * 1.001)
    assert list(b.exceeded(np.array([0.0, limit, 2 * limit]))) == [False, False, True]
    assert "run_robot.max_position_error" in b.reason(1.0, 2 * limit)
