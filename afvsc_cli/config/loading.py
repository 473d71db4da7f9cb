"""Experiment files: reading and validating (yaml.safe_load), writing, the JSON schema."""

from __future__ import annotations

from collections.abc import Sequence
from importlib.resources import files
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from ..config_types import Model
from ..errors import ConfigError
from .experiment import Experiment
from .messages import check_expanded_size, describe_validation_error


def _validated(model: type[Model], data: Any, source: str) -> Any:
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(describe_validation_error(exc, data, source)) from None


def parse_experiment(data: Any, source: str) -> Experiment:
    check_expanded_size(data, source)
    if not isinstance(data, dict):
        raise ConfigError(
            f"{source}: the file must hold a mapping of keys, not {type(data).__name__}"
        )
    result: Experiment = _validated(Experiment, data, source)
    return result


MAX_FLOW_DEPTH = 64  # [ and { levels (a quoted bracket counts too: no experiment needs 64)


def _flow_depth(text: str) -> int:
    """The deepest nesting of [ and { in the text, in one pass."""
    depth = top = 0
    for ch in text:
        if ch in "[{":
            depth += 1
            top = max(top, depth)
        elif ch in "]}":
            depth = max(0, depth - 1)
    return top


def load_experiment(path: Path | str, settings: Sequence[str] = ()) -> Experiment:
    """Read and validate an experiment file, `--set PATH=VALUE` settings applied; every
    failure is a one-line ConfigError (config/plausibility.py: hints and warnings)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot be read: {exc}") from None
    if _flow_depth(text) > MAX_FLOW_DEPTH:  # the YAML parser slows with depth: refuse first
        raise ConfigError(f"{path}: the YAML is nested more than {MAX_FLOW_DEPTH} levels deep")
    try:
        data = yaml.safe_load(text)
    except RecursionError:
        raise ConfigError(f"{path}: the YAML is nested too deeply") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else str(path)
        raise ConfigError(f"{where}: YAML syntax error: {exc.problem or exc.context}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: YAML error: {exc}") from None
    check_expanded_size(data, str(path))  # before anything walks the data
    from .plausibility import checked_experiment

    return checked_experiment(data, str(path), settings)


def default_experiment_path() -> Path:
    """The paper's experiment (Section 5.1) as shipped inside the package, for commands run
    without a CONFIG; configs/eight.yaml is its editable copy (the two are kept equal)."""
    return Path(str(files("afvsc_cli").joinpath("data", "eight.yaml")))


def dump_experiment(experiment: Experiment) -> str:
    return yaml.safe_dump(experiment.as_dict(), sort_keys=False)


def json_schema() -> dict[str, Any]:
    return Experiment.model_json_schema(by_alias=True)
