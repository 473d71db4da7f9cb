"""A run folder written as the run goes: config.yaml first, then timeseries.csv one flushed
row at a time (an unplugged robot or a crash keeps every row so far), summary.json last.

The folder has no summary.json until the run has ended, so an interrupted run never looks
complete; `simulate`'s folders are written atomically instead (outputs.write_run).
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..config import Experiment, dump_experiment
from ..errors import OutputError
from ..sim.run_folders import CSV_FORMAT, check_writable, write_text_atomic


class RunLog:
    """Streaming writer of one run folder."""

    def __init__(
        self, path: Path, experiment: Experiment, columns: Sequence[str], force: bool
    ) -> None:
        check_writable(path, force)
        self.path = path
        self.columns = tuple(columns)
        self.rows = 0
        try:
            if path.exists():
                shutil.rmtree(path)
            path.mkdir(parents=True)
            (path / "config.yaml").write_text(dump_experiment(experiment), encoding="utf-8")
            self._csv = open(path / "timeseries.csv", "w", encoding="utf-8", buffering=1)  # noqa: SIM115
            self._csv.write(",".join(self.columns) + "\n")
        except OSError as exc:
            raise OutputError(f"{path}: cannot write the run folder: {exc}") from None

    def append(self, row: Sequence[float]) -> None:
        """One row, flushed to the file (line buffering) before returning."""
        if len(row) != len(self.columns):
            raise ValueError(f"row of {len(row)} values for {len(self.columns)} columns")
        self._csv.write(",".join(CSV_FORMAT % v for v in row) + "\n")
        self.rows += 1

    def finish(self, summary: dict[str, Any]) -> None:
        """Close the time series and write summary.json (non-finite numbers as null)."""
        if not self._csv.closed:
            self._csv.close()
        text = json.dumps(_finite(summary), indent=2, allow_nan=False) + "\n"
        write_text_atomic(self.path / "summary.json", text)

    def close(self) -> None:
        if not self._csv.closed:
            self._csv.close()


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value
