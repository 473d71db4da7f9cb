from __future__ import annotations

import os
from pathlib import Path

import pytest

from afvsc_cli.config import Experiment, load_experiment

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def eight() -> Experiment:
    return load_experiment(ROOT / "configs" / "eight.yaml")
