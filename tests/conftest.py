from __future__ import annotations

import compileall
import os
import signal
from pathlib import Path

import pytest

from afvsc_cli.config import Experiment, load_experiment

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("MPLBACKEND", "Agg")

# A shell starts a background job with SIGINT and SIGQUIT ignored, and children inherit an
# ignored signal: the tests that press Ctrl-C on a child would then test nothing. Give the
# children the dispositions a terminal would.
for _number, _handler in (
    (signal.SIGINT, signal.default_int_handler),
    (signal.SIGQUIT, signal.SIG_DFL),
):
    if signal.getsignal(_number) == signal.SIG_IGN:
        signal.signal(_number, _handler)


def pytest_configure(config: pytest.Config) -> None:
    """Compile the package once before the workers start: the tests start the CLI a few
    hundred times, and under PYTHONDONTWRITEBYTECODE each start would compile every module
    it imports again (about 0.1 s of CPU each)."""
    if not hasattr(config, "workerinput"):  # the controller (or the one process), not a worker
        compileall.compile_dir(ROOT / "afvsc_cli", quiet=1)


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    """`-n auto`: one worker per CPU and one more, since the real-time robot tests mostly wait
    (on 2 idle cores the suite takes about 4 minutes this way, 4.6 with one per CPU)."""
    return (os.cpu_count() or 1) + 1


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Ready the suite for pytest-xdist's `--dist loadgroup` (pyproject.toml's addopts).

    A module whose tests share a module-scoped fixture runs in one worker, so that the fixture
    is built once; every other test goes to whichever worker is free. The modules holding slow
    tests (marked `slow`: real-time runs and long fits) start first, so that no worker is left
    with one of them at the end while the other waits; a module's tests stay together."""
    slow = set()
    for item in items:
        module = item.nodeid.split("::")[0]
        fixtures = item._fixtureinfo.name2fixturedefs.values()  # type: ignore[attr-defined]
        if any(d.scope in ("module", "class") for defs in fixtures for d in defs):
            item.add_marker(pytest.mark.xdist_group(module))
        if item.get_closest_marker("slow"):
            slow.add(module)
    items.sort(key=lambda item: item.nodeid.split("::")[0] not in slow)


@pytest.fixture(scope="session")
def eight() -> Experiment:
    return load_experiment(ROOT / "configs" / "eight.yaml")
