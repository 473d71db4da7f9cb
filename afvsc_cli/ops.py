"""Elementary operations for scalars (one run) and numpy arrays (a batch of runs).

The controllers and plant models are written once against this small namespace, so the
single-run simulator evaluates them on Python floats (fast for one run) and a batch engine
evaluates the same code on arrays of runs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import SimulationError


class ScalarOps:
    """Operations on Python floats."""

    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    sqrt = staticmethod(math.sqrt)
    hypot = staticmethod(math.hypot)
    atan2 = staticmethod(math.atan2)
    minimum = staticmethod(min)
    maximum = staticmethod(max)

    @staticmethod
    def sign(x: float) -> float:
        """sign with sign(0) = 0 (docs/model.md, gap 6)."""
        return float((x > 0.0) - (x < 0.0))

    @staticmethod
    def floor(x: float) -> float:
        return float(math.floor(x))

    @staticmethod
    def clip(x: float, lo: float, hi: float) -> float:
        return lo if x < lo else hi if x > hi else x

    @staticmethod
    def where(cond: Any, a: Any, b: Any) -> Any:
        return a if cond else b

    @staticmethod
    def guard_denominator(d: float, tol: float, what: str) -> float:
        """Raise where |d| < tol: a singular control law must not divide silently."""
        if abs(d) < tol:
            raise SimulationError(f"{what} = {d:.3g} is within {tol:g} of zero (singular)")
        return d


class ArrayOps:
    """Operations on numpy arrays (one element per run)."""

    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)
    sqrt = staticmethod(np.sqrt)
    hypot = staticmethod(np.hypot)
    atan2 = staticmethod(np.arctan2)
    minimum = staticmethod(np.minimum)
    maximum = staticmethod(np.maximum)
    sign = staticmethod(np.sign)
    clip = staticmethod(np.clip)
    floor = staticmethod(np.floor)

    @staticmethod
    def where(cond: Any, a: Any, b: Any) -> Any:
        return np.where(cond, a, b)

    @staticmethod
    def guard_denominator(d: np.ndarray, tol: float, what: str) -> np.ndarray:
        """Singular elements become NaN, which marks those runs as failed."""
        return np.where(np.abs(d) < tol, np.nan, d)


Ops = type[ScalarOps] | type[ArrayOps]
SCALAR: type[ScalarOps] = ScalarOps
ARRAY: type[ArrayOps] = ArrayOps
