import math
import tracemalloc

import numpy as np
import pytest

from afvsc_cli.config import (
    CircleTrajectory,
    DynamicPlant,
    KinematicPlant,
    LineTrajectory,
    Sampling,
)
from afvsc_cli.config.scenarios import Disturbances
from afvsc_cli.errors import ConfigError, SimulationError
from afvsc_cli.sim.batch import METRICS, batch_key, check_supported, simulate_batch
from afvsc_cli.sim.simulator import simulate
from afvsc_cli.studies.executors import InProcess, evaluate, plan


def _variant(exp, name, plant, i, duration=10.0):
    """Run i of a batch: gains, initial error, mass and PD gains all differ per run."""
    base = exp.for_controller(name)
    c = base.controllers[0]
    update = {"lambda_": (1.5 + 0.3 * i, 6.0 - 0.5 * i, 1.0 + 0.1 * i), "k": (0.1 + 0.05 * i, 0.1)}
    update.update(
        {"g": (0.1, 0.3 - 0.05 * i)} if c.kind == "vsc" else {"adaptation_rate": 1.0 + 0.5 * i}
    )
    traj = base.trajectory.model_copy(
        update={"initial_error": (0.15 - 0.04 * i, 0.2, 0.5 - 0.1 * i)}
    )
    robot = base.robot.model_copy(update={"mass": 120.0 + 20 * i, "inertia": 15.0656 + i})
    if isinstance(plant, DynamicPlant):
        plant = plant.model_copy(update={"kp_v": 40.0 + 5 * i, "initial_velocity": (0.01 * i, 0.0)})
    return base.model_copy(update={
        "controllers": [c.model_copy(update=update)], "trajectory": traj, "robot": robot,
        "plant": plant, "sampling": Sampling(dt=0.005, duration=duration)})  # fmt: skip


def _assert_matches_single_run(res, exps):
    for i, e in enumerate(exps):
        single = simulate(e).summary()
        for m in METRICS:
            assert res.summary(i)[m] == pytest.approx(single[m], abs=1e-9, rel=0), (i, m)


@pytest.mark.parametrize("plant", [KinematicPlant(), DynamicPlant(), DynamicPlant(saturate_torque=True)],
                         ids=["kinematic", "dynamic", "dynamic-saturated"])  # fmt: skip
@pytest.mark.parametrize("name", ["vsc", "afvsc"])
def test_batch_rms_equals_single_run_with_array_valued_parameters(eight, name, plant):
    exps = [_variant(eight, name, plant, i) for i in range(4)]
    assert len({batch_key(e) for e in exps}) == 1
    res = simulate_batch(exps)
    assert not res.failed.any() and res.series is None
    _assert_matches_single_run(res, exps)


@pytest.mark.parametrize("trajectory", [CircleTrajectory(radius=1.2), LineTrajectory(heading=0.4)])
def test_batch_covers_every_trajectory(eight, trajectory):
    exps = [_variant(eight, "afvsc", DynamicPlant(), i, duration=3.0) for i in range(3)]
    exps = [
        e.model_copy(
            update={
                "trajectory": trajectory.model_copy(
                    update={"initial_error": e.trajectory.initial_error}
                )
            }
        )
        for e in exps
    ]
    _assert_matches_single_run(simulate_batch(exps), exps)


@pytest.mark.parametrize("name", ["vsc", "afvsc"])
def test_paper_run_batch_equals_single_run_row_by_row(eight, name):
    exp = eight.for_controller(name)
    res = simulate_batch([exp, exp], keep_series=True)
    single = simulate(exp)
    batch = res.result(1)
    assert batch.columns == single.columns and batch.data.shape == single.data.shape == (
        10000,
        len(single.columns),
    )
    np.testing.assert_allclose(batch.data, single.data, rtol=0, atol=1e-9)
    for m in METRICS:
        assert batch.summary()[m] == pytest.approx(single.summary()[m], abs=1e-9, rel=0)


def test_singular_and_divergent_runs_fail_alone_and_are_never_averaged(eight):
    good = _variant(eight, "vsc", DynamicPlant(), 1, duration=2.0)
    singular = good.model_copy(
        update={
            "trajectory": good.trajectory.model_copy(
                update={"initial_error": (-1.0 / 6.0, 0.1, 0.0)}
            )
        }
    )
    singular = singular.model_copy(
        update={
            "controllers": [good.controllers[0].model_copy(update={"lambda_": (1.5, 6.0, 1.0)})]
        }
    )
    divergent = good.model_copy(update={"plant": DynamicPlant(kp_v=1e6, kp_omega=1e6)})
    exps = [good, singular, divergent]
    res = simulate_batch(exps[:2]), simulate_batch([good, divergent])
    (a, b) = res
    assert list(a.failed) == [False, True] and list(b.failed) == [False, True]
    assert "t=0.0000 s" in a.messages[1] and "singular" in a.messages[1]
    assert "not finite" in b.messages[1]
    assert all(math.isnan(a.summary(1)[m]) for m in METRICS)
    _assert_matches_single_run(a, [good])
    for e in (singular, divergent):
        with pytest.raises(SimulationError):
            simulate(e)
    with pytest.raises(SimulationError, match="singular"):
        a.result(1)


def test_check_supported_names_what_it_does_not_cover_and_the_sweep_falls_back(eight):
    with pytest.raises(ConfigError, match="one controller"):
        check_supported(eight)
    run = eight.for_controller("afvsc").model_copy(update={"sampling": Sampling(duration=1.0)})
    realistic = run.model_copy(update={"scenario": "realistic"})
    with pytest.raises(ConfigError, match="does not cover scenario 'realistic'"):
        check_supported(realistic)
    # a section the engine covers only at its default, set to a value that changes nothing
    # (a seed alone is inert with every random source off: the engine covers it)
    check_supported(run.model_copy(update={"disturbances": Disturbances(seed=5)}))
    limits = run.controllers[0].model_copy(update={"command_limits": (100.0, 100.0)})
    other = run.model_copy(update={"controllers": [limits]})  # only for conditional integration
    with pytest.raises(ConfigError, match="does not cover controllers"):
        check_supported(other)
    chunks, reasons = plan([run, other])
    assert [c.batch for c in chunks] == [True, False] and "command_limits" in reasons[0]
    outcomes, _ = evaluate([run, other], InProcess())
    assert [o.engine for o in outcomes] == ["batch", "single"]
    for m in METRICS:
        assert outcomes[0].metrics[m] == pytest.approx(outcomes[1].metrics[m], abs=1e-9, rel=0)
    with pytest.raises(ConfigError, match="--engine batch"):
        plan([other], engine="batch")


def test_structural_differences_split_batches(eight):
    run = eight.for_controller("afvsc")
    c = run.controllers[0]
    moved = c.model_copy(
        update={
            "breakpoints": c.breakpoints.model_copy(update={"sigma1": (-0.4, -0.2, 0.0, 0.2, 0.4)})
        }
    )
    keys = {batch_key(run), batch_key(run.model_copy(update={"controllers": [moved]})),
            batch_key(run.model_copy(update={"plant": KinematicPlant()}))}  # fmt: skip
    assert len(keys) == 3
    with pytest.raises(ValueError, match="share"):
        simulate_batch([run, run.model_copy(update={"plant": KinematicPlant()})])


def test_summaries_stream_in_little_memory(eight):
    run = eight.for_controller("afvsc").model_copy(update={"sampling": Sampling(duration=0.1)})
    tracemalloc.start()
    res = simulate_batch([run] * 10000)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert res.metrics["rms_xy_e"].shape == (10000,)
    assert peak < 60e6  # the state of 10,000 runs; no time series
