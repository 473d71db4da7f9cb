"""A few hundred bytes of YAML must never cost more than a fraction of a second: aliases
that expand to a huge structure, deep nesting, and error messages quoting such values.
Times are the process's CPU time: what the file costs, whatever else the machine runs."""

from __future__ import annotations

import time

import pytest

from afvsc_cli.config import load_experiment
from afvsc_cli.errors import ConfigError


def _anchors(levels: int) -> list[str]:
    """a: ten strings; b: ten a's; ...: 10**levels values behind the last anchor."""
    names = "abcdefghij"[:levels]
    lines = [f'  {names[0]}: &{names[0]} ["x","x","x","x","x","x","x","x","x","x"]']
    for prev, name in zip(names, names[1:]):
        lines.append(f"  {name}: &{name} [" + ",".join([f"*{prev}"] * 10) + "]")
    return lines


def _bomb(tmp_path, levels: int, use: str) -> tuple[str, object]:
    last = "abcdefghij"[levels - 1]
    text = "name: e\nextra:\n" + "\n".join(_anchors(levels)) + "\n" + use.format(last) + "\n"
    path = tmp_path / "bomb.yaml"
    path.write_text(text)
    return text, path


@pytest.mark.parametrize(
    "use",
    ["controllers: *{}", "trajectory: *{}", "sampling: {{duration: *{}}}", "robot: {{model: *{}}}"],
)
@pytest.mark.parametrize("levels", [5, 9])
def test_an_alias_expanding_file_fails_fast_with_a_short_message(tmp_path, use, levels):
    text, path = _bomb(tmp_path, levels, use)
    assert len(text) < 600
    t0 = time.process_time()
    with pytest.raises(ConfigError) as err:
        load_experiment(path)
    assert time.process_time() - t0 < 0.5
    message = str(err.value)
    assert message.startswith(str(path)) and len(message) < 600 and "\n" not in message
    if levels == 9:  # 10**9 values: refused before validation
        assert "expands to more than" in message


def test_an_alias_that_holds_itself_and_deep_nesting_are_refused(tmp_path):
    path = tmp_path / "loop.yaml"
    path.write_text("name: e\ncontrollers: &c [*c]\n")
    with pytest.raises(ConfigError, match="refers to the value that holds it"):
        load_experiment(path)
    for text in ("[" * 3000 + "]" * 3000, "\n" + "- " * 300 + "x", "{a: " * 60 + "1" + "}" * 60):
        path.write_text(f"name: e\ncontrollers: {text}\n")
        t0 = time.process_time()
        with pytest.raises(ConfigError, match="nested" if text[0] == "[" else None):
            load_experiment(path)
        assert time.process_time() - t0 < 0.5, text[:10]
