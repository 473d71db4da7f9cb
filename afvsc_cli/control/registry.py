"""The registry of control laws: one registration per law, read by the experiment's
controller section, by `build_controller` and by the run summaries.

Adding a law: a new module beside these (its configuration with a `kind`, its step
function, `LAW = Law(...)`) and its entry in `LAWS`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Union

from pydantic import Field

from . import afvsc, boundary_layer, kanayama, super_twisting, vsc
from .law import KinematicController, Law, NamedController

# The order is the order of the kinds in messages and in the schema.
LAWS: tuple[Law, ...] = (vsc.LAW, afvsc.LAW, boundary_layer.LAW, kanayama.LAW, super_twisting.LAW)

KINDS: tuple[str, ...] = tuple(law.kind for law in LAWS)
_BY_CONFIG = {law.config: law for law in LAWS}

if TYPE_CHECKING:
    ControllerConfig = NamedController
else:  # the section of any registered law, told apart by its `kind`
    ControllerConfig = Annotated[
        Union[tuple(law.config for law in LAWS)],  # noqa: UP007 (a union built at run time)
        Field(discriminator="kind"),
    ]


def law_for(config: NamedController) -> Law:
    """The registered law of a validated controller section."""
    return _BY_CONFIG[type(config)]


def build_controller(
    config: NamedController, command_limits: tuple[float, float] | None = None
) -> KinematicController:
    """The controller object for a validated controller section; `command_limits` (|v_c|,
    |omega_c| where commands saturate) serve AFVSC's conditional integration."""
    return law_for(config).build(config, command_limits)
