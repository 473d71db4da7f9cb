"""`afvsc sweep CONFIG`: grids and random draws over config fields, one sweep.csv."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from ..config import load_experiment
from ..errors import ConfigError
from ..sim.budget import check_study, duration_field
from ..studies.executors import Outcome, evaluate, make_executor
from ..studies.sweep import Variant, build_spec, variants
from ..studies.sweep_results import (
    SweepFolder,
    aggregate,
    check_sweep_dir,
    dump_yaml,
    rows,
    spec_document,
    to_csv,
    to_markdown,
)
from .common import reports_errors
from .progress import run_progress


@reports_errors
def sweep_command(
    config: Annotated[
        Path, typer.Argument(help="experiment YAML file (may hold a sweep: section)")
    ],
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            help="PATH=start:stop:count, PATH=v1,v2,... or PATH~uniform(a,b) / PATH~normal(mu,sd) (repeatable)",
        ),
    ] = None,
    seeds: Annotated[
        int | None, typer.Option("--seeds", help="runs per grid point, seeds 0..N-1")
    ] = None,
    controller: Annotated[
        list[str] | None, typer.Option("--controller", help="run only this controller (repeatable)")
    ] = None,
    name: Annotated[str | None, typer.Option("--name", help="sweep folder name")] = None,
    out: Annotated[Path, typer.Option("--out", help="results folder")] = Path("results"),
    duration: Annotated[float | None, typer.Option("--duration", help="run length, s")] = None,
    keep_runs: Annotated[
        bool, typer.Option("--keep-runs", help="also write every run's folder")
    ] = False,
    workers: Annotated[int | None, typer.Option("--workers", help="local worker processes")] = None,
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="Dask scheduler address, tcp://HOST:PORT")
    ] = None,
    engine: Annotated[
        str, typer.Option("--engine", help="auto (batch where covered), batch, or single")
    ] = "auto",
    force: Annotated[
        bool, typer.Option("--force", help="replace an existing sweep folder")
    ] = False,
) -> None:
    """Run every combination of the grid axes x seeds x controllers; write sweep.csv,
    aggregate.csv, aggregate.md and sweep.yaml under OUT/<experiment>/sweep/<name>/."""
    experiment = load_experiment(config)
    spec = build_spec(str(config), experiment.sweep, set_ or (), seeds, controller or (), name)
    runs = variants(experiment, spec, str(config), duration)
    try:  # every run length within the memory budget, with the runs computed at once
        check_study([v.experiment for v in runs], duration_field(duration), workers or 1)
    except ConfigError as exc:
        raise ConfigError(f"{config}: {exc}") from None
    target = out / experiment.name / "sweep" / spec.folder_name(experiment)
    check_sweep_dir(target, force)  # refuse before computing anything
    executor = make_executor(workers, scheduler)
    console = Console(stderr=True)
    started = time.perf_counter()
    with SweepFolder(target, force) as folder:
        width = len(str(len(runs) - 1))

        def write_runs(outcomes: list[Outcome]) -> None:
            for o in outcomes:
                v = runs[o.index]
                folder.write_run(f"{v.index:0{width}d}-{v.controller}", v, o)

        try:
            with run_progress(console, len(runs), "sweep") as advance:
                exps = [v.experiment for v in runs]
                outcomes, reasons = evaluate(
                    exps, executor, engine, keep_runs, advance, write_runs if keep_runs else None
                )
        finally:
            close = getattr(executor, "close", None)
            if close is not None:
                close()
        table = rows(spec, runs, outcomes)
        agg = aggregate(spec, table)
        title = f"{experiment.name}: sweep {target.name} ({len(runs)} runs)"
        folder.write_text("sweep.csv", to_csv(table))
        folder.write_text("aggregate.csv", to_csv(agg))
        folder.write_text("aggregate.md", to_markdown(spec, agg, title))
        folder.write_text(
            "sweep.yaml", dump_yaml(spec_document(spec, str(config), experiment, len(runs)))
        )
        folder.commit()
    _print_summary(
        Console(), runs, outcomes, agg, reasons, target, time.perf_counter() - started, title
    )


def _print_summary(
    console: Console,
    runs: list[Variant],
    outcomes: list[Outcome],
    agg: list[dict[str, object]],
    reasons: list[str],
    target: Path,
    wall: float,
    title: str,
) -> None:
    shown = [r for r in agg if r["metric"] in ("rms_xy_e", "rms_theta_e", "chattering_omega_c")]
    table = Table(title=title)
    keys = [k for k in shown[0] if k not in ("metric",) and k not in _STAT_KEYS] if shown else []
    for col in (*keys, "metric", "n", "failed", "mean", "std", "95% CI of the mean"):
        table.add_column(col, justify="left" if col in (*keys, "metric") else "right")
    for r in shown[:60]:
        ci = "-" if r["n"] == 0 else f"[{r['ci95_low']:.4g}, {r['ci95_high']:.4g}]"
        mean = "-" if r["n"] == 0 else f"{r['mean']:.4g}"
        std = "-" if r["n"] == 0 else f"{r['std']:.3g}"
        table.add_row(
            *(str(r[k]) for k in keys),
            str(r["metric"]),
            str(r["n"]),
            str(r["failed"]),
            mean,
            std,
            ci,
        )
    if len(shown) > 60:
        table.caption = f"first 60 of {len(shown)} rows: see aggregate.md"
    console.print(table)
    failed = [o for o in outcomes if o.status == "failed"]
    single = sum(o.engine == "single" for o in outcomes)
    if single and reasons:
        console.print(
            f"{single} run(s) used the single-run simulator: {'; '.join(reasons)}", highlight=False
        )
    if failed:
        console.print(
            f"{len(failed)} of {len(runs)} run(s) failed (excluded from the statistics); "
            f"first: run {failed[0].index}: {failed[0].message}",
            highlight=False,
        )
    console.print(f"{len(runs)} runs in {wall:.1f} s: {target}", highlight=False)


_STAT_KEYS = ("n", "failed", "mean", "std", "ci95_low", "ci95_high", "p2.5", "p97.5", "min", "max")
