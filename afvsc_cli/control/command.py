"""What a kinematic controller computes at one sample, and the base of stateless laws
(shared by all controllers)."""

from __future__ import annotations

from typing import Any, NamedTuple


class Command(NamedTuple):
    """What a controller computes at t_k; comp is the term subtracted in (27) or (30)."""

    v_c: Any
    omega_c: Any
    sigma1: Any
    sigma2: Any
    sigma1_star: Any
    sigma2_star: Any
    comp1: Any
    comp2: Any
    extra: tuple[Any, ...] = ()


class Memoryless:
    """A control law without state of its own: its state is the empty tuple."""

    def initial_state(self, ops: Any = None, like: Any = 0.0) -> tuple[()]:
        return ()
