"""The `afvsc` application: registers one command per module."""

from __future__ import annotations

import typer

from .. import __version__
from .emulate_robot import emulate_robot_command
from .probe import probe_command
from .report import report_command
from .run_robot import run_robot_command
from .schema import schema_command
from .simulate import simulate_command
from .sweep import sweep_command
from .tune import tune_command

app = typer.Typer(
    name="afvsc",
    help="Trajectory tracking with VSC and AFVSC on a differential robot: simulate, report, run.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
app.command("simulate")(simulate_command)
app.command("schema")(schema_command)
app.command("report")(report_command)
app.command("run-robot")(run_robot_command)
app.command("emulate-robot")(emulate_robot_command)
app.command("probe")(probe_command)
app.command("sweep")(sweep_command)
app.command("tune")(tune_command)


def _version(value: bool) -> None:
    if value:
        print(__version__)
        raise typer.Exit()


@app.callback()
def main(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="print the version"
    ),
) -> None:
    """afvsc command line."""


def run() -> None:
    app()
