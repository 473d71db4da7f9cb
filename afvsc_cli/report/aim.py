"""Aiming the report: a time window for the figures, a choice of controllers, a pattern
naming the scenarios, experiments, sweeps or tune folders to report. Pure."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from fnmatch import fnmatchcase

import numpy as np

from .tables import Group


@dataclass(frozen=True)
class Aim:
    """What the report covers; the defaults cover everything."""

    window: tuple[float, float] | None = None  # s, the figures' time axis
    controllers: tuple[str, ...] = ()  # controller names (as the config names them)
    only: str = ""  # glob over experiment, experiment/scenario, folder paths

    def describe(self) -> list[str]:
        """The choices in words, for index.md and the figures' titles."""
        out = []
        if self.window is not None:
            out.append(f"figures over t in [{self.window[0]:g}, {self.window[1]:g}] s "
                       "(tables over whole runs)")  # fmt: skip
        if self.controllers:
            out.append("controllers " + ", ".join(self.controllers))
        if self.only:
            out.append(f"only {self.only!r}")
        return out

    def matches(self, *names: str) -> bool:
        """Whether a group, sweep or tune folder known by any of `names` is reported. A
        path name also matches through its leading parts (`eight` matches `eight/sweep/k`)."""
        if not self.only:
            return True
        candidates = set()
        for name in names:
            parts = name.split("/")
            candidates |= {"/".join(parts[: k + 1]) for k in range(len(parts))}
        return any(fnmatchcase(c, self.only) for c in candidates)


def parse_window(text: str) -> tuple[float, float]:
    """'10:20' -> (10.0, 20.0); ValueError naming the option unless 0 <= T0 < T1."""
    head, sep, tail = text.partition(":")
    try:
        t0, t1 = float(head), float(tail)
    except ValueError:
        t0 = t1 = math.nan
    if not sep or not (math.isfinite(t0) and math.isfinite(t1)) or not 0 <= t0 < t1:
        raise ValueError(f"--window {text!r}: give T0:T1 in seconds with 0 <= T0 < T1, e.g. 10:20")
    return t0, t1


def parse_controllers(text: str) -> tuple[str, ...]:
    """'vsc, afvsc' -> ('vsc', 'afvsc'); names are checked against the runs later."""
    names = tuple(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    if not names:
        raise ValueError(f"--controllers {text!r}: give controller names, comma-separated")
    return names


def aim_groups(groups: list[Group], aim: Aim) -> list[Group]:
    """The groups the aim names, each keeping only the chosen controllers' runs; ValueError
    when a chosen controller is in none of them."""
    kept = [
        g for g in groups if aim.matches(g.experiment, f"{g.experiment}/{g.scenario}", g.folder)
    ]
    if aim.controllers:
        present = sorted({r.controller for g in kept for r in g.runs})
        unknown = [c for c in aim.controllers if c not in present]
        if unknown:
            raise ValueError(
                f"--controllers: unknown controller {', '.join(map(repr, unknown))} "
                f"(use a comma-separated list of {', '.join(present)})"
            )
        kept = [
            dataclasses.replace(g, runs=[r for r in g.runs if r.controller in aim.controllers])
            for g in kept
        ]
        kept = [g for g in kept if g.runs]
    note = "; ".join(aim.describe())
    return [dataclasses.replace(g, aim=note) for g in kept]


def windowed(group: Group, window: tuple[float, float] | None) -> Group:
    """The group with each run's rows inside the window (for the figures); ValueError when
    the window holds no row of some run."""
    if window is None:
        return group
    runs = []
    for r in group.runs:
        t = r.column("t")
        keep = (t >= window[0]) & (t <= window[1])
        if np.count_nonzero(keep) < 2:
            raise ValueError(
                f"--window {window[0]:g}:{window[1]:g}: run {r.rel} has t in "
                f"[{t[0]:g}, {t[-1]:g}] s, fewer than two rows in the window"
            )
        runs.append(dataclasses.replace(r, data=r.data[keep]))
    return dataclasses.replace(group, runs=runs)
