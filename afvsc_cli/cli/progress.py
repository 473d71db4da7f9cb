"""Progress on a terminal (rich): work done, elapsed and remaining time; nothing at all when
the output is not a terminal (a pipe, a file, CI logs)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

from rich.console import Console
from rich.live import Live
from rich.progress import (
    BarColumn,
    Progress,
    SpinnerColumn,
    TaskProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table
from rich.text import Text


def progress_console() -> Console:
    """stderr, so that stdout keeps only the results."""
    return Console(stderr=True)


def results_console() -> Console:
    """stdout, for tables and results. On a terminal its width (tables narrow their wrapped
    headers, names are not broken); on a pipe or a file no width limit, so no name or path
    is folded or cut to 80 columns."""
    console = Console()
    return console if console.is_terminal else Console(width=10_000)


def print_table(console: Console, table: Table) -> None:
    """A table whole: where a terminal is narrower than the table, it is printed at its
    own width (the terminal wraps the lines; no name or number is cut)."""
    need = console.measure(table, options=console.options.update_width(10_000)).maximum
    if need > console.width:
        console = Console(file=console.file, width=need, force_terminal=console.is_terminal)
    console.print(table)


def _columns(unit_text: str) -> tuple[object, ...]:
    return (
        SpinnerColumn(),
        TextColumn("[bold]{task.description}"),
        BarColumn(bar_width=24),
        TaskProgressColumn(),
        TextColumn(unit_text),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
    )


@contextmanager
def run_progress(console: Console, total: int, label: str) -> Iterator[Callable[[float], None]]:
    """Yield `advance(runs)`; the bar shows runs done, elapsed time and the time left."""
    if not console.is_terminal:
        yield lambda runs: None
        return
    columns = _columns("{task.completed:.0f}/{task.total:.0f} runs")
    with Progress(*columns, console=console, transient=False) as bar:  # type: ignore[arg-type]
        task = bar.add_task(label, total=total)
        yield lambda runs: bar.advance(task, runs)


class WorkProgress:
    """advance(units) as work is done within an item; done() as each item ends (the bar
    then stands at the items' total weight so far, whatever was advanced)."""

    def __init__(self, update: Callable[..., None], weights: list[int]) -> None:
        self._update, self._weights = update, weights
        self._items, self._at, self._item_start = 0, 0, 0

    def advance(self, units: int) -> None:
        item_end = self._item_start + self._weights[self._items]
        self._at = min(self._at + units, item_end)
        self._update(completed=self._at)

    def done(self) -> None:
        self._item_start += self._weights[self._items]
        self._items += 1
        self._at = self._item_start
        self._update(completed=self._at, done=self._items)


@contextmanager
def weighted_progress(
    console: Console, weights: list[int], label: str, unit: str = "runs"
) -> Iterator[WorkProgress | None]:
    """Yield a WorkProgress on a terminal (None elsewhere). The bar moves by units of work
    (e.g. rows), so the time left is estimated from the work, and counts items done."""
    if not console.is_terminal:
        yield None
        return
    columns = _columns("{task.fields[done]}/{task.fields[items]} " + unit)
    with Progress(*columns, console=console, transient=False) as bar:  # type: ignore[arg-type]
        task = bar.add_task(label, total=sum(weights), done=0, items=len(weights))
        yield WorkProgress(lambda **kw: bar.update(task, **kw), weights)


class LiveLine:
    """One line redrawn in place on a terminal (rich Live), nothing elsewhere."""

    def __init__(self, console: Console) -> None:
        self.console = console
        self._live: Live | None = None

    def show(self, text: str) -> None:
        if not self.console.is_terminal:
            return
        if self._live is None:
            self._live = Live(Text(text), console=self.console, refresh_per_second=4,
                              transient=True)  # fmt: skip
            self._live.start()
        else:
            self._live.update(Text(text))

    def close(self) -> None:
        if self._live is not None:
            self._live.stop()
            self._live = None
