"""--help reads like any Unix tool's: flags as flags, values by what they are, CONFIG."""

import re
import subprocess
import sys

import pytest

COMMANDS = ("simulate", "report", "sweep", "tune", "run-robot", "probe", "emulate-robot", "schema")


def _help(*args: str) -> str:
    r = subprocess.run([sys.executable, "-m", "afvsc_cli", *args, "--help"], capture_output=True,
                       text=True, timeout=60, env={"COLUMNS": "80", "PATH": ""})  # fmt: skip
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.mark.parametrize("command", COMMANDS)
def test_help_shows_flags_as_flags_and_arguments_in_capitals(command):
    text = _help(command)
    assert not re.search(r"<(bool|path|list\[str\]|float|int|str)>", text), text
    assert "{" not in text.splitlines()[0], text
    assert re.search(r"^  --help +Show this message", text, re.M)
    assert all(len(line) <= 80 for line in text.splitlines())


def test_usage_lines_name_the_arguments():
    assert _help("simulate").startswith("Usage: afvsc simulate [OPTIONS] CONFIG\n")
    text = _help("simulate")
    assert re.search(r"^  --force +replace", text, re.M)  # no value after a flag
    assert re.search(r"^  --out DIR +", text, re.M)
    assert re.search(r"^  --controller NAME +", text, re.M)
