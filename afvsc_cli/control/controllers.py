"""Kinematic controllers: VSC (27) and AFVSC (30)-(35), as pure step functions.

A controller is `step(state, x_e, y_e, theta_e, v_r, omega_r, dt) -> (Command, next_state)`:
everything is evaluated at t_k, and `next_state` is the controller state at t_k + dt, with
dt the controller's sample period (forward Euler for the adaptive law). The same code runs
on floats and on numpy arrays. The rivals are in `rivals.py`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from operator import mul
from typing import Any

import numpy as np

from ..config import (
    AfvscController,
    Controller,
    KanayamaController,
    SuperTwistingController,
    VscBoundaryLayerController,
    VscController,
)
from ..errors import ConfigError
from ..ops import SCALAR, Ops
from .command import Command, Memoryless
from .membership import Partition
from .rivals import Kanayama, SuperTwisting, VscBoundaryLayer
from .sliding_surfaces import Lambda, sliding_terms


@dataclass(frozen=True)
class Vsc(Memoryless):
    """v = -B0s^-1 A0s - G sign(sigma*) - K sigma* (27)."""

    lam: Lambda
    k: tuple[float, float]
    g: tuple[float, float]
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
        c1, c2 = self.g[0] * ops.sign(ss1), self.g[1] * ops.sign(ss2)
        v_c = u1 - c1 - self.k[0] * ss1  # (27)
        omega_c = u2 - c2 - self.k[1] * ss2
        return Command(v_c, omega_c, s1, s2, ss1, ss2, c1, c2), state


AfvscState = tuple[Sequence[Any], Sequence[Any]]


@dataclass(frozen=True)
class Remedies:
    """Changes to (35) against adaptation windup (docs/windup.md); the defaults change nothing."""

    leakage: tuple[float, float] = (0.0, 0.0)  # sigma-modification rate per surface, 1/s
    beta_max: tuple[float, float] | None = None  # projection box per surface
    command_limits: tuple[float, float] | None = None  # conditional integration: |v|, |omega|
    dead_zone: tuple[float, float] = (0.0, 0.0)  # no adaptation while |sigma*| < this

    @property
    def active(self) -> bool:
        """Whether any remedy changes (35); numbers may be arrays of runs (a batch)."""
        rates = (*self.leakage, *self.dead_zone)
        bounded = self.beta_max is not None or self.command_limits is not None
        return bounded or any(_nonzero(r) for r in rates)


@dataclass(frozen=True)
class Afvsc:
    """v = -B0s^-1 A0s - F_hat(sigma*) - K sigma* (30); F_hat by (31), beta by (35)."""

    lam: Lambda
    k: tuple[float, float]
    partitions: tuple[Partition, Partition]
    rate: float = 1.0
    remedies: Remedies = Remedies()
    extra_columns: tuple[str, ...] = field(init=False)
    _remedied_law: bool = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_remedied_law", self.remedies.active)
        cols = tuple(
            f"beta{n + 1}_{m + 1}"
            for n, p in enumerate(self.partitions)
            for m in range(len(p.peaks))
        )
        object.__setattr__(self, "extra_columns", cols)

    def initial_state(self, ops: Ops = SCALAR, like: Any = 0.0) -> AfvscState:
        """beta(0) = 0 (Section 5); `like` gives the shape (a float or an array of runs)."""
        zero = 0.0 * like
        return [zero] * len(self.partitions[0].peaks), [zero] * len(self.partitions[1].peaks)

    def step(
        self,
        state: AfvscState,
        x_e: Any,
        y_e: Any,
        theta_e: Any,
        v_r: Any,
        omega_r: Any,
        dt: float,
        ops: Ops = SCALAR,
    ) -> tuple[Command, AfvscState]:
        beta1, beta2 = state
        s1, s2, ss1, ss2, u1, u2 = sliding_terms(x_e, y_e, theta_e, v_r, omega_r, self.lam, ops)
        psi1 = self.partitions[0].weights(ss1, ops)  # (29), (40)
        psi2 = self.partitions[1].weights(ss2, ops)
        f1 = _dot(beta1, psi1)  # (31)
        f2 = _dot(beta2, psi2)
        v_c = u1 - f1 - self.k[0] * ss1  # (30)
        omega_c = u2 - f2 - self.k[1] * ss2
        g1, g2 = self.rate * dt * ss1, self.rate * dt * ss2  # (35), forward Euler
        if self._remedied_law:
            nxt = self._remedied(beta1, beta2, psi1, psi2, ss1, ss2, v_c, omega_c, dt, ops)
        else:
            nxt = (
                [b + g1 * p for b, p in zip(beta1, psi1)],
                [b + g2 * p for b, p in zip(beta2, psi2)],
            )
        return Command(v_c, omega_c, s1, s2, ss1, ss2, f1, f2, (*beta1, *beta2)), nxt

    def _remedied(
        self,
        beta1: Sequence[Any],
        beta2: Sequence[Any],
        psi1: Sequence[Any],
        psi2: Sequence[Any],
        ss1: Any,
        ss2: Any,
        v_c: Any,
        omega_c: Any,
        dt: float,
        ops: Ops,
    ) -> AfvscState:
        """(35) with leakage, projection, conditional integration and a dead zone."""
        rm = self.remedies
        out = []
        for n, (beta, psi, ss, u) in enumerate(
            ((beta1, psi1, ss1, v_c), (beta2, psi2, ss2, omega_c))
        ):
            gain = self.rate * dt * ss
            if _nonzero(rm.dead_zone[n]):  # Peterson and Narendra 1982
                gain = gain * ops.where(abs(ss) < rm.dead_zone[n], 0.0, 1.0)
            if rm.command_limits is not None:  # adaptation moves u by -sign(sigma*)
                lim = rm.command_limits[n]
                deeper = ((u >= lim) & (ss < 0.0)) | ((u <= -lim) & (ss > 0.0))
                gain = gain * ops.where(deeper, 0.0, 1.0)
            keep = 1.0 - self.rate * dt * rm.leakage[n]  # sigma-modification
            new = [keep * b + gain * p for b, p in zip(beta, psi)]
            if rm.beta_max is not None:  # projection onto the box |beta| <= beta_max
                bm = rm.beta_max[n]
                new = [ops.clip(b, -bm, bm) for b in new]
            out.append(new)
        return out[0], out[1]


def _nonzero(x: Any) -> bool:
    """x != 0 for a float, for any run of an array of runs."""
    return bool(np.any(x != 0.0))


def _dot(a: Sequence[Any], b: Sequence[Any]) -> Any:
    return sum(map(mul, a, b))


KinematicController = Vsc | Afvsc | VscBoundaryLayer | Kanayama | SuperTwisting


def build_controller(
    config: Controller, command_limits: tuple[float, float] | None = None
) -> KinematicController:
    """The controller object for a validated controller configuration; `command_limits`
    (|v_c|, |omega_c| where commands saturate) serve AFVSC's conditional integration."""
    lam = (config.lambda_[0], config.lambda_[1], config.lambda_[2])
    if isinstance(config, KanayamaController):
        return Kanayama(lam=lam, kx=config.kx, ky=config.ky, ktheta=config.ktheta)
    k = (config.k[0], config.k[1])
    if isinstance(config, VscController):
        return Vsc(lam=lam, k=k, g=(config.g[0], config.g[1]))
    if isinstance(config, VscBoundaryLayerController):
        return VscBoundaryLayer(lam=lam, k=k, g=config.g, phi=config.phi)
    if isinstance(config, SuperTwistingController):
        return SuperTwisting(lam=lam, k=k, k1=config.k1, k2=config.k2)
    assert isinstance(config, AfvscController)
    parts = (
        Partition.from_peaks(config.breakpoints.sigma1),
        Partition.from_peaks(config.breakpoints.sigma2),
    )
    limits = None
    if config.conditional_integration:
        limits = config.command_limits or command_limits
        if limits is None:
            raise ConfigError(
                f"controllers: {config.name}: conditional integration needs the command limits"
            )
    remedies = Remedies(
        leakage=config.leakage,
        beta_max=config.beta_max,
        command_limits=limits,
        dead_zone=config.dead_zone,
    )
    return Afvsc(lam=lam, k=k, partitions=parts, rate=config.adaptation_rate, remedies=remedies)
