"""The `afvsc` application: registers one command per module."""

from __future__ import annotations

import typer

from .. import __version__
from .emulate_robot import emulate_robot_command
from .help import Command
from .identify import identify_command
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
    rich_markup_mode=None,  # plain help: flags as flags, arguments as CONFIG
)
app.command("simulate", cls=Command)(simulate_command)
app.command("schema", cls=Command)(schema_command)
app.command("report", cls=Command)(report_command)
app.command("run-robot", cls=Command)(run_robot_command)
app.command("emulate-robot", cls=Command)(emulate_robot_command)
app.command("probe", cls=Command)(probe_command)
app.command("sweep", cls=Command)(sweep_command)
app.command("tune", cls=Command)(tune_command)
app.command("identify", cls=Command)(identify_command)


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
    app(prog_name="afvsc")
