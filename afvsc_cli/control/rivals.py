"""Rival chattering remedies with the interface and outputs of `controllers.py`.

- `VscBoundaryLayer`: (27) with sign(sigma*) replaced by sat(sigma*/phi), the boundary layer
  of Slotine and Sastry (1983), Slotine and Li, Applied Nonlinear Control (1991) 7.3.
- `Kanayama`: v = v_r cos(theta_e) + Kx x_e, omega = omega_r + v_r (Ky y_e + Ktheta sin
  theta_e), Kanayama, Kimura, Miyazaki and Noguchi, "A stable tracking control method for
  an autonomous mobile robot", ICRA 1990.
- `SuperTwisting`: (27) with G sign(sigma*) replaced by the super-twisting algorithm (Levant
  1993; Moreno and Osorio 2008), per surface
  c = k1 |s|^(1/2) sign(s) + z, z_dot = k2 sign(s), discretised by forward Euler over the
  controller's sample period (z(t_k + dt) = z + dt k2 sign(s), z(0) = 0).

`comp1, comp2` hold the term subtracted from the equivalent control (what replaces
G sign(sigma*)); for Kanayama, which has none, they hold the negated feedback part,
v_c = v_r cos(theta_e) - comp1, omega_c = omega_r - comp2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..ops import SCALAR, Ops
from .command import Command, Memoryless
from .sliding_surfaces import Lambda, diagonalised, sliding_terms, surfaces


@dataclass(frozen=True)
class VscBoundaryLayer(Memoryless):
    """v = -B0s^-1 A0s - G sat(sigma*/phi) - K sigma*; phi -> 0 gives VSC (27)."""

    lam: Lambda
    k: tuple[float, float]
    g: tuple[float, float]
    phi: tuple[float, float]
    extra_columns: tuple[str, ...] = ()

    def step(
        self,
        state: tuple[()],
        x_e: Any,
        y_e: Any,
        theta_e: Any,
        v_r: Any,
        omega_r: Any,
        dt: float,
        ops: Ops = SCALAR,
    ) -> tuple[Command, tuple[()]]:
        s1, s2, ss1, ss2, u1, u2 = sliding_terms(x_e, y_e, theta_e, v_r, omega_r, self.lam, ops)
        c1 = self.g[0] * ops.clip(ss1 / self.phi[0], -1.0, 1.0)
        c2 = self.g[1] * ops.clip(ss2 / self.phi[1], -1.0, 1.0)
        v_c = u1 - c1 - self.k[0] * ss1  # (27), sign -> sat
        omega_c = u2 - c2 - self.k[1] * ss2
        return Command(v_c, omega_c, s1, s2, ss1, ss2, c1, c2), state


@dataclass(frozen=True)
class Kanayama(Memoryless):
    """Kanayama et al. (1990); sigma, sigma* are only logged, on the surfaces of `lam`."""

    lam: Lambda
    kx: float
    ky: float
    ktheta: float
    extra_columns: tuple[str, ...] = ()

    def step(
        self,
        state: tuple[()],
        x_e: Any,
        y_e: Any,
        theta_e: Any,
        v_r: Any,
        omega_r: Any,
        dt: float,
        ops: Ops = SCALAR,
    ) -> tuple[Command, tuple[()]]:
        s1, s2 = surfaces(x_e, y_e, theta_e, self.lam)  # (10), logged only
        ss1, ss2 = diagonalised(s1, s2, x_e, y_e, self.lam)
        c1 = -self.kx * x_e
        c2 = -v_r * (self.ky * y_e + self.ktheta * ops.sin(theta_e))
        v_c = v_r * ops.cos(theta_e) - c1
        omega_c = omega_r - c2
        return Command(v_c, omega_c, s1, s2, ss1, ss2, c1, c2), state


SuperTwistingState = tuple[Any, Any]


@dataclass(frozen=True)
class SuperTwisting:
    """v = -B0s^-1 A0s - STA(sigma*) - K sigma*; the integral terms z are logged."""

    lam: Lambda
    k: tuple[float, float]
    k1: tuple[float, float]
    k2: tuple[float, float]
    extra_columns: tuple[str, ...] = ("z1", "z2")

    def initial_state(self, ops: Ops = SCALAR, like: Any = 0.0) -> SuperTwistingState:
        zero = 0.0 * like
        return zero, zero

    def step(
        self,
        state: SuperTwistingState,
        x_e: Any,
        y_e: Any,
        theta_e: Any,
        v_r: Any,
        omega_r: Any,
        dt: float,
        ops: Ops = SCALAR,
    ) -> tuple[Command, SuperTwistingState]:
        z1, z2 = state
        s1, s2, ss1, ss2, u1, u2 = sliding_terms(x_e, y_e, theta_e, v_r, omega_r, self.lam, ops)
        sg1, sg2 = ops.sign(ss1), ops.sign(ss2)
        c1 = self.k1[0] * ops.sqrt(abs(ss1)) * sg1 + z1
        c2 = self.k1[1] * ops.sqrt(abs(ss2)) * sg2 + z2
        v_c = u1 - c1 - self.k[0] * ss1
        omega_c = u2 - c2 - self.k[1] * ss2
        nxt = (z1 + dt * self.k2[0] * sg1, z2 + dt * self.k2[1] * sg2)
        return Command(v_c, omega_c, s1, s2, ss1, ss2, c1, c2, (z1, z2)), nxt
