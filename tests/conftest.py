from __future__ import annotations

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


@pytest.fixture(scope="session")
def eight() -> Experiment:
    return load_experiment(ROOT / "configs" / "eight.yaml")
