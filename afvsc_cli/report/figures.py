"""The paper's figure set for one group of runs (Figs 4, 6-9, 11-14, 16-19), drawn with Agg.

Drawing (draw_figure, the draw_* functions) returns a matplotlib Figure, or draws into a
Figure or SubFigure one passes; saving (render_figure, render_all) is apart. No pyplot and
no backend selection: a figure gets its own Agg canvas, so importing this module leaves a
notebook's or script's matplotlib backend alone.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Collection
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure, SubFigure

from ..paper import paper_figure
from .runs import Run
from .tables import Group

DPI = 120
MAX_POINTS = 4000  # per line, for drawing only (tables use every row)
# Axes titles at a fixed height: nothing sits above the axes, and placing them by their
# neighbours' extents costs ~10% of the drawing time.
RC: dict[Any, Any] = {"axes.titley": 1.0}
LEGEND_COLUMNS = 6
LEGEND_ROW = 0.28  # in
PANELS_PER_ROW = 4  # Figs 9/14/19: controllers per row of panels
REF_STYLE: dict[str, Any] = {"color": "black", "linestyle": "--", "linewidth": 1.0}

# topic -> what the paper's figure shows, as its caption says it
CAPTIONS = {
    "reference": "eight-shape reference trajectory (a) and velocities (b)",
    "tracking": "trajectory tracking (a), posture tracking errors (b)",
    "velocities": "control velocities (a) and executed velocities (b)",
    "surfaces": "sliding surfaces sigma1, sigma1* (a) and sigma2, sigma2* (b)",
    "compensation": "auxiliary velocity tracking errors and compensations",
}
TOPICS = tuple(CAPTIONS)
# The scenarios' figure numbers when a group's scenario is not one of the paper's.
Into = Figure | SubFigure | None  # draw into one's own figure or subfigure, or a new one
GENERIC = {"tracking": "6/11/16", "velocities": "7/12/17", "surfaces": "8/13/18",
           "compensation": "9/14/19"}  # fmt: skip


def figure_stem(group: Group, topic: str) -> str:
    """File name without extension: the paper's figure number first, where it has one."""
    n = paper_figure(group.scenario, topic)
    return f"fig{n:02d}_{topic}" if n else topic


def figure_title(group: Group, topic: str) -> str:
    n = paper_figure(group.scenario, topic)
    ref = f"paper Fig {n}" if n else f"as paper Figs {GENERIC[topic]}"
    return f"{group.title}: {CAPTIONS[topic]} ({ref})"


def draw_figure(group: Group, topic: str, fig: Into = None) -> Figure | SubFigure:
    """One figure of the group, titled as in the report: a new Figure, or drawn into `fig`
    (a Figure or SubFigure of one's own, laid out in its size) and returned."""
    with matplotlib.rc_context(RC):
        drawn = DRAW[topic](group, fig)
        drawn.suptitle(figure_title(group, topic), fontsize=11)
    return drawn


def render_figure(group: Group, topic: str, folder: Path, formats: tuple[str, ...]) -> list[Path]:
    """Draw one figure of the group and save it in every format; return the files."""
    paths = [folder / f"{figure_stem(group, topic)}.{ext}" for ext in formats]
    fig = draw_figure(group, topic)
    assert isinstance(fig, Figure)
    with matplotlib.rc_context(RC):
        for path, ext in zip(paths, formats):
            save_atomic(fig, path, ext)
    return paths


# Work for forked workers: set before the pool forks, so no run data is pickled.
_JOBS: list[tuple[Group, Path]] = []


def _render_task(task: tuple[int, str, tuple[str, ...]]) -> list[Path]:
    i, topic, formats = task
    group, folder = _JOBS[i]
    return render_figure(group, topic, folder, formats)


def render_all(
    jobs: list[tuple[Group, Path]],
    formats: tuple[str, ...],
    workers: int,
    advance: Callable[[], None] = lambda: None,
) -> list[dict[str, list[Path]]]:
    """Every figure of every (group, folder); per group, topic -> files. Figures are drawn
    in `workers` forked processes where the platform forks, else one after the other;
    advance() is called as each figure is saved."""
    tasks = [(i, topic, formats) for i in range(len(jobs)) for topic in TOPICS]
    workers = min(workers, len(tasks))
    global _JOBS
    _JOBS = jobs
    try:
        if workers > 1 and "fork" in multiprocessing.get_all_start_methods():
            ctx = multiprocessing.get_context("fork")
            with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
                results = [_advanced(r, advance) for r in pool.map(_render_task, tasks)]
        else:
            results = [_advanced(_render_task(t), advance) for t in tasks]
    finally:
        _JOBS = []
    out: list[dict[str, list[Path]]] = [{} for _ in jobs]
    for (i, topic, _), paths in zip(tasks, results):
        out[i][topic] = paths
    return out


def _advanced(paths: list[Path], advance: Callable[[], None]) -> list[Path]:
    advance()
    return paths


def save_atomic(fig: Figure, path: Path, ext: str) -> None:
    """Save beside the target under a temporary name, then rename into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.partial")
    try:
        extra: dict[str, Any] = {"pil_kwargs": {"compress_level": 1}} if ext == "png" else {}
        fig.savefig(tmp, format=ext, dpi=DPI, metadata=_metadata(ext), **extra)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _metadata(ext: str) -> dict[str, str | None]:
    # No timestamps or software versions in the files: the same runs give the same bytes.
    if ext == "png":
        return {"Software": None}
    if ext == "pdf":
        return {"Creator": None, "Producer": None, "CreationDate": None}
    if ext == "svg":
        return {"Date": None, "Creator": None}
    return {}


def _thin(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """At most ~MAX_POINTS points keeping each bucket's min and max, so chattering shows."""
    n = len(t)
    if n <= MAX_POINTS:
        return t, y
    per = int(np.ceil(n / (MAX_POINTS // 2)))
    m = n // per * per
    tb, yb = t[:m].reshape(-1, per), y[:m].reshape(-1, per)
    lo, hi = np.argmin(yb, axis=1), np.argmax(yb, axis=1)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    rows = np.arange(len(yb))
    tt = np.column_stack([tb[rows, first], tb[rows, second]]).ravel()
    yy = np.column_stack([yb[rows, first], yb[rows, second]]).ravel()
    return np.concatenate([tt, t[m:]]), np.concatenate([yy, y[m:]])


def _smooth_on_top(y: np.ndarray) -> float:
    """A zorder above the default lines' (2) that is higher the smoother the series, so a
    smooth command stays visible in front of a chattering one's band."""
    swing = float(np.ptp(y)) if len(y) else 0.0
    tv = float(np.sum(np.abs(np.diff(y)))) / swing if swing > 0 else 0.0
    return 2.0 + 1.0 / (1.0 + tv)


def _line(ax: Axes, run: Run, x: str, y: str, **style: Any) -> None:
    if x == "t":
        values = run.column(y)
        style.setdefault("zorder", _smooth_on_top(values))
        ax.plot(*_thin(run.column("t"), values), **style)
    else:
        ax.plot(run.column(x), run.column(y), **style)


# Six and more lines stay apart by their dash pattern as well as their colour.
LINESTYLES: tuple[Any, ...] = ("-", "--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)))
# y-limits from the well-behaved series: a series whose 1-99% span is more than this many
# times the typical one (the lower median) is drawn clipped and marked in the legend.
ROBUST_PERCENTILES = (1.0, 99.0)
OUTLIER_SPAN = 4.0
CLIPPED = " (clipped)"


def _styles(group: Group) -> list[dict[str, Any]]:
    """colour and line style per run."""
    return [
        {"color": c, "linestyle": LINESTYLES[i % len(LINESTYLES)]}
        for i, c in enumerate(_colours(group))
    ]


def robust_limits(
    series: list[np.ndarray],
    always: list[np.ndarray] = (),  # type: ignore[assignment]
) -> tuple[tuple[float, float] | None, list[int]]:
    """(y-limits, indices of the series they clip) from the well-behaved series, or (None, [])
    when none stands out. `always` (the reference) is inside the limits whatever it does."""
    finite = [y[np.isfinite(y)] for y in series]
    widths = [float(np.subtract(*np.percentile(y, ROBUST_PERCENTILES)[::-1])) if y.size else 0.0
              for y in finite]  # fmt: skip
    if len(widths) < 2:
        return None, []
    typical = sorted(widths)[(len(widths) - 1) // 2]
    good = [i for i, w in enumerate(widths) if w <= OUTLIER_SPAN * typical and finite[i].size]
    if len(good) == len(series) or not good or typical <= 0.0:
        return None, []
    kept = [finite[i] for i in good] + [y[np.isfinite(y)] for y in always]
    lo, hi = (
        min(float(y.min()) for y in kept if y.size),
        max(float(y.max()) for y in kept if y.size),
    )
    pad = 0.05 * (hi - lo) or 0.05 * max(abs(hi), 1.0)
    lo, hi = lo - pad, hi + pad
    clipped = [i for i, y in enumerate(finite) if y.size and (y.min() < lo or y.max() > hi)]
    return (lo, hi), clipped


def _clip_axes(ax: Axes, group: Group, column: str, reference: str | None = None) -> set[int]:
    """Limit ax to the well-behaved runs' `column`; return the runs drawn clipped."""
    always = [group.runs[0].column(reference)] if reference else []
    limits, clipped = robust_limits([r.column(column) for r in group.runs], always)
    if limits is not None:
        ax.set_ylim(*limits)
    return set(clipped)


def _colours(group: Group) -> list[Any]:
    n = len(group.runs)
    if n <= 10:
        return [f"C{i}" for i in range(n)]
    return [matplotlib.colormaps["viridis"](i / (n - 1)) for i in range(n)]


def _figure(
    width: float, height: float, legend_entries: int, into: Into = None
) -> tuple[Figure | SubFigure, dict[str, float]]:
    """A figure, taller by one legend row per LEGEND_COLUMNS entries past the first row, and
    fixed margins in inches for its gridspec (tight_layout would draw every figure twice);
    given `into`, that figure or subfigure at its own size instead."""
    rows = -(-legend_entries // LEGEND_COLUMNS)
    if into is not None:
        width, height = into.bbox.width / into.dpi, into.bbox.height / into.dpi
    else:
        height += LEGEND_ROW * max(rows - 1, 0)
    margins = {
        "left": 0.95 / width, "right": 1 - 0.25 / width, "bottom": (0.75 + LEGEND_ROW * rows) / height,
        "top": 1 - 0.8 / height, "wspace": 0.22, "hspace": 0.38,
    }  # fmt: skip
    if into is not None:
        return into, margins
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig, margins


def _path(ax: Axes, group: Group, with_runs: bool, clipped: Collection[int] = ()) -> None:
    ref = group.runs[0]
    ax.plot(ref.column("x_r"), ref.column("y_r"), label="reference", **REF_STYLE)
    if with_runs:
        for i, (run, style) in enumerate(zip(group.runs, _styles(group))):
            label = run.label + (CLIPPED if i in clipped else "")
            _line(ax, run, "x", "y", linewidth=1.0, label=label, **style)
            ax.plot(
                run.column("x")[:1], run.column("y")[:1], "o", color=style["color"], markersize=4
            )
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)


def _finish(fig: Figure | SubFigure, axes: list[Axes], ncol: int) -> Figure | SubFigure:
    for ax in axes:
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=min(ncol, LEGEND_COLUMNS), fontsize=9)
    return fig


def _time_axes(fig: Figure | SubFigure, spec: object, labels: list[str]) -> list[Axes]:
    axes: list[Axes] = []
    for i, label in enumerate(labels):
        ax = fig.add_subplot(spec[i], sharex=axes[0] if axes else None)  # type: ignore[index]
        ax.set_ylabel(label)
        axes.append(ax)
    for ax in axes[:-1]:  # one time axis per stack, at its foot
        ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("t [s]")
    return axes


def draw_reference(group: Group, into: Into = None) -> Figure | SubFigure:
    """Fig 4: the reference path (a) and v_r, omega_r (b)."""
    fig, margins = _figure(11, 5.5, 1, into)
    gs = fig.add_gridspec(2, 2, width_ratios=(1.1, 1), **margins)
    ax = fig.add_subplot(gs[:, 0])
    _path(ax, group, with_runs=False)
    ax.set_title("(a) reference path", fontsize=10)
    axes = _time_axes(fig, [gs[0, 1], gs[1, 1]], ["v_r [m/s]", "omega_r [rad/s]"])
    ref = group.runs[0]
    _line(axes[0], ref, "t", "v_r", color="black", label="reference")
    _line(axes[1], ref, "t", "omega_r", color="black")
    axes[0].set_title("(b) reference velocities", fontsize=10)
    return _finish(fig, [ax, *axes], 1)


def draw_tracking(group: Group, into: Into = None) -> Figure | SubFigure:
    """Figs 6/11/16: path vs reference (a), posture errors x_e, y_e, theta_e (b), their
    y-limits from the well-behaved runs (a lost run is drawn clipped and marked)."""
    fig, margins = _figure(12, 6.5, len(group.runs) + 1, into)
    gs = fig.add_gridspec(3, 2, width_ratios=(1.1, 1), **margins)
    ax = fig.add_subplot(gs[:, 0])
    names = [("x_e", "x_e [m]"), ("y_e", "y_e [m]"), ("theta_e", "theta_e [rad]")]
    axes = _time_axes(fig, [gs[i, 1] for i in range(3)], [n[1] for n in names])
    clipped = set().union(*(_clip_axes(a, group, col) for a, (col, _) in zip(axes, names)))
    _path(ax, group, with_runs=True, clipped=clipped)
    ax.set_title("(a) trajectory tracking", fontsize=10)
    for run, style in zip(group.runs, _styles(group)):
        for a, (col, _) in zip(axes, names):
            _line(a, run, "t", col, linewidth=0.9, **style)
    axes[0].set_title("(b) posture tracking errors", fontsize=10)
    return _finish(fig, [ax, *axes], len(group.runs) + 1)


def draw_velocities(group: Group, into: Into = None) -> Figure | SubFigure:
    """Figs 7/12/17: control velocities (a), executed velocities vs reference (b). Each
    panel's y-limits come from its well-behaved series; a run drawn clipped (a wound-up
    controller's commands) says so in the legend."""
    fig, margins = _figure(12, 6.5, len(group.runs) + 1, into)
    gs = fig.add_gridspec(2, 2, **margins)
    left = _time_axes(fig, [gs[0, 0], gs[1, 0]], ["v_c [m/s]", "omega_c [rad/s]"])
    right = _time_axes(fig, [gs[0, 1], gs[1, 1]], ["v [m/s]", "omega [rad/s]"])
    panels = ((left[0], "v_c", "v_r"), (left[1], "omega_c", "omega_r"), (right[0], "v", "v_r"),
              (right[1], "omega", "omega_r"))  # fmt: skip
    clipped: set[int] = set()
    for ax, col, ref_col in panels:
        clipped |= _clip_axes(ax, group, col, ref_col)
    for i, (run, style) in enumerate(zip(group.runs, _styles(group))):
        label = {"label": run.label + (CLIPPED if i in clipped else "")}
        for ax, col, _ in panels:
            _line(ax, run, "t", col, linewidth=0.8, **style, **(label if ax is left[0] else {}))
    ref = group.runs[0]
    _line(left[0], ref, "t", "v_r", label="reference v_r, omega_r", **REF_STYLE)
    for a, col in ((left[1], "omega_r"), (right[0], "v_r"), (right[1], "omega_r")):
        _line(a, ref, "t", col, **REF_STYLE)
    left[0].set_title("(a) control velocities", fontsize=10)
    right[0].set_title("(b) executed velocities", fontsize=10)
    return _finish(fig, [*left, *right], len(group.runs) + 1)


def draw_surfaces(group: Group, into: Into = None) -> Figure | SubFigure:
    """Figs 8/13/18: sigma1, sigma1* (a) and sigma2, sigma2* (b); sigma solid, sigma* dashed."""
    fig, margins = _figure(11, 6.5, len(group.runs) + 2, into)
    gs = fig.add_gridspec(2, 1, **margins)
    axes = _time_axes(fig, [gs[0], gs[1]], ["sigma1, sigma1* [m]", "sigma2, sigma2* [m & rad]"])
    clipped = _clip_axes(axes[0], group, "sigma1") | _clip_axes(axes[1], group, "sigma2")
    for j, (run, c) in enumerate(zip(group.runs, _colours(group))):
        label = run.label + (CLIPPED if j in clipped else "")
        for a, i in zip(axes, (1, 2)):
            _line(a, run, "t", f"sigma{i}", color=c, linewidth=0.9, label=label)
            _line(a, run, "t", f"sigma{i}_star", color=c, linewidth=0.9, linestyle="--")
    axes[0].plot([], [], color="0.3", label="solid: sigma (10)")
    axes[0].plot([], [], color="0.3", linestyle="--", label="dashed: sigma* (24)")
    axes[0].set_title("(a) sigma1 (solid), sigma1* (dashed)", fontsize=10)
    axes[1].set_title("(b) sigma2 (solid), sigma2* (dashed)", fontsize=10)
    return _finish(fig, axes, len(group.runs) + 2)


def draw_compensation(group: Group, into: Into = None) -> Figure | SubFigure:
    """Figs 9/14/19: v_e = v_c - v and the compensation terms, one column per controller."""
    n = len(group.runs)
    cols, rows = min(n, PANELS_PER_ROW), -(-n // PANELS_PER_ROW)
    fig, margins = _figure(max(6.0, 4.2 * cols), 1.6 + 4.9 * rows, 2, into)
    gs = fig.add_gridspec(2 * rows, cols, **margins)
    axes: list[Axes] = []
    for j, run in enumerate(group.runs):
        r, c = divmod(j, PANELS_PER_ROW)
        top = fig.add_subplot(gs[2 * r, c], sharex=axes[0] if axes else None)
        bottom = fig.add_subplot(gs[2 * r + 1, c], sharex=top)
        _line(top, run, "t", "v_e", color="C0", linewidth=0.8, label="velocity error v_e, omega_e")
        _line(top, run, "t", "comp1", color="C3", linewidth=0.8, label="compensation comp1, comp2")
        _line(bottom, run, "t", "omega_e", color="C0", linewidth=0.8)
        _line(bottom, run, "t", "comp2", color="C3", linewidth=0.8)
        top.set_title(f"({_letter(j)}) {run.label}", fontsize=10)
        top.set_ylabel("v_e, comp1 [m/s]")
        bottom.set_ylabel("omega_e, comp2 [rad/s]")
        bottom.set_xlabel("t [s]")
        top.tick_params(labelbottom=False)
        axes += [top, bottom]
    return _finish(fig, axes, 2)


def _letter(j: int) -> str:
    """(a), (b), ... (z), (aa), (ab), ..."""
    return _letter(j // 26 - 1) + chr(ord("a") + j % 26) if j >= 26 else chr(ord("a") + j)


DRAW: dict[str, Callable[[Group, Into], Figure | SubFigure]] = {
    "reference": draw_reference,
    "tracking": draw_tracking,
    "velocities": draw_velocities,
    "surfaces": draw_surfaces,
    "compensation": draw_compensation,
}
