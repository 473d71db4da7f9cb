"""Controller configurations: the paper's VSC (27) and AFVSC (30)-(35), and the rivals."""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, field_validator

from .base import (
    Gain2,
    Model,
    NamedController,
    NonNegative,
    NonNegativePair,
    Positive,
    PositivePair,
    SurfaceController,
)


class VscController(SurfaceController):
    """Classical VSC (27)."""

    kind: Literal["vsc"] = "vsc"
    g: Gain2 = Field((0.1, 0.3), description="G = diag(g1, g2), Table 3")


class Breakpoints(Model):
    """Peaks of NB, NM, NS, ZE, PS, PM, PB per surface; feet at the neighbouring peaks (Table 1)."""

    sigma1: tuple[float, ...] = (-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3)
    sigma2: tuple[float, ...] = (-0.5, -0.33, -0.16, 0.0, 0.16, 0.33, 0.5)

    @field_validator("sigma1", "sigma2")
    @classmethod
    def _increasing(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if len(v) < 2:
            raise ValueError("needs at least two breakpoints")
        if any(b <= a for a, b in zip(v, v[1:])):
            raise ValueError("breakpoints must be strictly increasing")
        return v


class AfvscController(SurfaceController):
    """Adaptive fuzzy VSC (30) with the adaptive law (35)."""

    kind: Literal["afvsc"] = "afvsc"
    breakpoints: Breakpoints = Breakpoints()
    adaptation_rate: NonNegative = Field(1.0, description="gain of (35) (docs/model.md, gap 9)")
    # Remedies for adaptation windup (docs/windup.md), all off by default: (35) as published.
    leakage: NonNegativePair = Field(
        (0.0, 0.0),
        description="sigma-modification, beta_dot = rate (sigma* psi - leakage beta), 1/s "
        "(Ioannou and Kokotovic 1983)",
    )
    beta_max: PositivePair | None = Field(
        None,
        description="projection of the consequents onto |beta| <= beta_max per surface "
        "(Ioannou and Sun 1996, section 8.5)",
    )
    conditional_integration: bool = Field(
        False,
        description="no adaptation while a command is saturated and sigma* drives it further "
        "into saturation (conditional integration, Astrom and Hagglund 1995)",
    )
    dead_zone: NonNegativePair = Field(
        (0.0, 0.0),
        description="no adaptation while |sigma*| < dead_zone per surface "
        "(Peterson and Narendra 1982)",
    )
    command_limits: tuple[Positive, Positive] | None = Field(
        None,
        description="[v m/s, omega rad/s] for conditional_integration; null = the "
        "scenario's command limits",
    )


# --- rival kinematic controllers -------------------------------------------------------


class VscBoundaryLayerController(SurfaceController):
    """(27) with sign replaced by sat(sigma*/phi) (Slotine and Sastry 1983)."""

    kind: Literal["vsc_boundary_layer"] = "vsc_boundary_layer"
    g: Gain2 = Field((0.1, 0.3), description="G = diag(g1, g2), Table 3")
    phi: PositivePair = Field(
        (0.1, 0.16), description="boundary-layer widths; default: half-widths of ZE in Table 1"
    )


class KanayamaController(NamedController):
    """v = v_r cos(theta_e) + Kx x_e, omega = omega_r + v_r (Ky y_e + Ktheta sin(theta_e))
    (Kanayama, Kimura, Miyazaki, Noguchi, ICRA 1990); lambda only to log sigma, sigma*."""

    kind: Literal["kanayama"] = "kanayama"
    kx: NonNegative = Field(10.0, description="1/s (Kanayama et al. 1990: 10 /s)")
    ky: NonNegative = Field(64.0, description="1/m^2 (Kanayama et al. 1990: 6.4e-3 /cm^2)")
    ktheta: NonNegative = Field(16.0, description="1/m (Kanayama et al. 1990: 0.16 /cm)")


# Levant (2003) gains for a perturbation with |d_dot| <= L: k1 = 1.5 sqrt(L), k2 = 1.1 L,
# with L = [0.1 m/s^2, 0.5 rad/s^2] above the eight's reference accelerations (0.07, 0.35).
_STA_L = (0.1, 0.5)


class SuperTwistingController(SurfaceController):
    """(27) with G sign(sigma*) replaced by the super-twisting algorithm (Levant 1993)."""

    kind: Literal["super_twisting"] = "super_twisting"
    k1: Gain2 = Field(
        (1.5 * math.sqrt(_STA_L[0]), 1.5 * math.sqrt(_STA_L[1])),
        description="gain of |sigma*|^(1/2) sign(sigma*); default 1.5 sqrt(L)",
    )
    k2: Gain2 = Field(
        (1.1 * _STA_L[0], 1.1 * _STA_L[1]),
        description="gain of the integral of sign(sigma*); default 1.1 L",
    )


Controller = Annotated[
    VscController
    | AfvscController
    | VscBoundaryLayerController
    | KanayamaController
    | SuperTwistingController,
    Field(discriminator="kind"),
]
