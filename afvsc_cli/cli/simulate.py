"""`afvsc simulate CONFIG`: run each controller and write its run folder."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from ..config import load_experiment
from ..errors import ConfigError
from ..paper import paper_rms
from ..sim.budget import check_run, duration_field
from ..sim.run_folders import check_writable, run_dir, summary_document, write_run
from ..sim.simulator import simulate
from .common import reports_errors


@reports_errors
def simulate_command(
    config: Annotated[Path, typer.Argument(help="experiment YAML file")],
    out: Annotated[Path, typer.Option("--out", help="results folder")] = Path("results"),
    controller: Annotated[
        list[str] | None, typer.Option("--controller", help="run only this controller (repeatable)")
    ] = None,
    duration: Annotated[float | None, typer.Option("--duration", help="run length, s")] = None,
    force: Annotated[bool, typer.Option("--force", help="replace existing run folders")] = False,
) -> None:
    """Simulate the experiment: CSV time series, summary.json and config.yaml per controller."""
    experiment = load_experiment(config)
    names = controller or [c.name for c in experiment.controllers]
    try:
        runs = [experiment.for_controller(n, duration) for n in names]
        for r in runs:  # refuse what would not fit in memory before computing anything
            check_run(r, duration_field(duration))
    except ConfigError as exc:
        raise ConfigError(f"{config}: {exc}") from None
    targets = [run_dir(out, r, r.controllers[0].name) for r in runs]
    for target in targets:  # refuse before computing anything
        check_writable(target, force)
    table = Table(title=f"{experiment.name}: RMS of the errors, {experiment.scenario} scenario")
    for col in (
        "controller",
        "xy_e [m]",
        "paper",
        "theta_e [rad]",
        "paper",
        "TV(omega_c) [rad/s²]",
        "run length",
    ):
        first = col == "controller"
        table.add_column(col, justify="left" if first else "right", no_wrap=first)
    written = []
    for run, target in zip(runs, targets):
        result = simulate(run)
        summary = summary_document(run, result.summary(), result.status)
        write_run(target, run, result.columns, result.data, summary, force)
        c = run.controllers[0]
        paper = paper_rms(run.scenario, c.kind, run.trajectory.kind)
        table.add_row(
            c.name,
            f"{summary['rms_xy_e']:.4f}",
            f"{paper[1]:.4f}" if paper else "-",
            f"{summary['rms_theta_e']:.4f}",
            f"{paper[2]:.4f}" if paper else "-",
            f"{summary['chattering_omega_c']:.3g}",
            f"{summary['duration']:g} s",
        )
        written.append(f"{c.name}: {target}")
        if paper:
            table.caption = f"paper: {paper[0]}; TV = total variation per second (chattering)"
    console = Console()
    console.print(table)
    for line in written:
        console.print(line, highlight=False)
