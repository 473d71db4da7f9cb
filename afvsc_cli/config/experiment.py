"""Typed experiment configuration (pydantic v2), loaded from YAML with yaml.safe_load."""

from __future__ import annotations

import hashlib
import json
import math
import reprlib
from collections.abc import Sequence
from importlib.resources import files
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_serializer,
    model_validator,
)

from ..errors import ConfigError, ProtocolError
from ..robot_models import robot_model
from .base import Angle, Model, NonNegative, Positive
from .controllers import (  # noqa: F401 (re-exported: the controller models)
    AfvscController,
    Breakpoints,
    Controller,
    KanayamaController,
    SuperTwistingController,
    VscBoundaryLayerController,
    VscController,
)
from .robot_defaults import known_model, robot_section, with_model_defaults, with_model_firmware
from .scenarios import Disturbances, Odometry

NAME_PATTERN = r"^[A-Za-z0-9_.-]+$"  # experiment names: safe in a folder name
UnitInterval = Annotated[float, Field(ge=0.0, le=1.0)]
MAX_TIMING_CYCLE = 1_000_000  # packet cycles: 28 h at 100 ms

# --- trajectory ------------------------------------------------------------------------


class _TrajectoryBase(Model):
    initial_error: tuple[float, float, Angle] = Field(
        (0.15, 0.2, math.pi / 6),
        description="q_e(0) = [x_e, y_e, theta_e] in the robot frame of (7), m, m, rad",
    )


class EightTrajectory(_TrajectoryBase):
    """Eight shape (41): x_r = -Ax cos(2 pi (t+phase)/T), y_r = -Ay sin(4 pi (t+phase)/T)."""

    kind: Literal["eight"] = "eight"
    x_amplitude: Positive = Field(1.5, description="Ax, m (3 pi/50 = 2 pi Ax / T in (41))")
    y_amplitude: Positive = Field(1.5, description="Ay, m (6 pi/50 = 4 pi Ay / T in (41))")
    period: Positive = Field(50.0, description="T, s: one lap of the eight")
    phase: float = Field(12.5, description="time offset, s (50/4 in (41))")


class CircleTrajectory(_TrajectoryBase):
    kind: Literal["circle"] = "circle"
    radius: Positive = Field(1.0, description="m")
    speed: Positive = Field(0.3, description="m/s")


class LineTrajectory(_TrajectoryBase):
    kind: Literal["line"] = "line"
    speed: Positive = Field(0.3, description="m/s")
    heading: Angle = Field(0.0, description="rad")


Trajectory = Annotated[
    EightTrajectory | CircleTrajectory | LineTrajectory, Field(discriminator="kind")
]


# --- sampling, robot, plant ------------------------------------------------------------


MAX_DURATION = 1e6  # s (11.6 days); memory sets the practical limit (sim/budget.py)


def _whole_multiple(total: float, step: float) -> bool:
    n = total / step
    if not math.isfinite(n):
        return False
    return abs(n - round(n)) <= 1e-6 * max(1.0, n) and round(n) >= 1


class Sampling(Model):
    """The plant's integration step, the run length and the controller's sample period."""

    dt: float = Field(0.005, ge=1e-6, le=1.0, description="plant integration step, s")
    duration: Positive = Field(
        50.0, le=MAX_DURATION, description="run length, s (docs/model.md, gap 3)"
    )
    control_period: Positive | None = Field(
        None,
        le=10.0,
        description="controller sample period, s, a whole number of dt (zero-order hold in "
        "between); null = the scenario's default: dt (ideal), 0.1 s packet cycle (realistic)",
    )
    command_delay: int | None = Field(
        None,
        ge=0,
        le=1000,
        description="whole control periods between computing a command and applying it; "
        "null = the scenario's default: 0 (ideal), 1 (realistic)",
    )

    @model_validator(mode="after")
    def _whole_steps(self) -> Sampling:
        if not _whole_multiple(self.duration, self.dt):
            raise ValueError("duration must be a whole number of dt steps")
        if self.control_period is not None:
            check_control_period(self.dt, self.duration, self.control_period)
        return self

    @property
    def steps(self) -> int:
        """Integration steps of the run."""
        return int(round(self.duration / self.dt))


def check_control_period(dt: float, duration: float, period: float) -> None:
    """A control period must hold a whole number of dt, and the run a whole number of it."""
    if not _whole_multiple(period, dt):
        raise ValueError(f"control_period {period:g} s must be a whole number of dt = {dt:g} s")
    if not _whole_multiple(duration, period):
        raise ValueError(
            f"duration {duration:g} s must be a whole number of control periods ({period:g} s)"
        )


# The robot's packet (SIP) cycle and the transport delay of the realistic scenario's
# defaults: docs/protocol.md section 9 (100 ms), one cycle of delay.
PACKET_CYCLE = 0.1
TRANSPORT_DELAY = 1


class Robot(Model):
    """The robot: `model` (an ARIA subclass in the model table) fills the keys not given,
    the PowerBot's from Table 6 (docs/model.md, gap 5), the others' as docs/robot.md says."""

    model: str = Field("powerbot", description="robot model name (ARIA's subclass)")
    mass: Positive = Field(120.0, description="body mass, kg")
    inertia: Positive = Field(
        15.0656, description="moment of inertia about the axle centre, kg m^2"
    )
    wheel_radius: Positive = Field(0.135, description="m")
    half_wheel_separation: Positive = Field(0.268, description="b, m (2/DiffConvFactor/2)")
    com_offset: float = Field(0.0, description="d, centre of mass ahead of the axle, m")
    max_wheel_torque: Positive = Field(20.45, description="motor torque limit, N m")
    max_linear_velocity: Positive = Field(2.1, description="m/s")
    max_angular_velocity: Positive = Field(5.24, description="rad/s")

    @model_validator(mode="before")
    @classmethod
    def _model_defaults(cls, data: Any) -> Any:
        m = known_model(data.get("model", "powerbot")) if isinstance(data, dict) else None
        return {**robot_section(m), **data} if m is not None else data

    @field_validator("model")
    @classmethod
    def _known_model(cls, v: str) -> str:
        try:
            robot_model(v)
        except ProtocolError as exc:
            raise ValueError(str(exc)) from None
        return v


class KinematicPlant(Model):
    """The robot executes the commanded velocities exactly: (1) alone."""

    kind: Literal["kinematic"] = "kinematic"


class DynamicPlant(Model):
    """(1)-(2) driven by the firmware's PD velocity loop (4)-(5), Table 3 gains."""

    kind: Literal["dynamic"] = "dynamic"
    pd_output: Literal["acceleration", "torque"] = Field(
        "acceleration",
        description="acceleration: the PD gives v_dot, torque by computed torque; "
        "torque: the PD gives body force/torque, (4) read literally (docs/model.md, gap 5)",
    )
    kp_v: NonNegative = 40.0
    kp_omega: NonNegative = 40.0
    kd_v: NonNegative = 20.0
    kd_omega: NonNegative = 20.0
    eta_v: Positive = 1.0
    eta_omega: Positive = 1.0
    saturate_torque: bool = Field(False, description="clip wheel torques to max_wheel_torque")
    initial_velocity: tuple[float, float] = Field((0.0, 0.0), description="[v, omega] at t = 0")


Plant = Annotated[KinematicPlant | DynamicPlant, Field(discriminator="kind")]


class FirmwareTiming(Model):
    """When a command takes effect, cycle by cycle (scenario: realistic and the emulator).

    The robot's own cycle is not in phase with the client's: a command sent after SIP j is
    in force from `sampling.command_delay` cycles later plus the phase, a fraction of a
    cycle; while the phase is below `late_window` the robot picks the command up one cycle
    later still. Each run draws its starting phase uniformly from `phase` and lets it walk
    by a normal step of `phase_walk` per cycle, from `disturbances.seed` (stream 5). The
    first command of a run (the robot at rest) waits one more cycle with probability
    `start_late` (stream 6), whatever the phase.
    `late_share` [a, b] draws instead, per run, the share of late cycles from Beta(a, b)
    and `late_spell` [median, sigma] the mean length of its late spells (cycles, log-normal),
    and makes the late cycles a two-state chain with that share and spell (stream 7; the
    phase is still drawn, late_window then unused); `afvsc identify` over several runs fits
    both. `late_cycles` replaces the drawn late cycles by given ones (a recorded run's, as
    `afvsc identify --replay-timing` finds them).
    """

    phase: tuple[UnitInterval, UnitInterval] = Field(
        (0.0, 1.0), description="[low, high): range of the per-run phase draw, cycles"
    )
    phase_walk: NonNegative = Field(
        0.01, description="std of the phase's change per cycle (random walk), cycles"
    )
    late_window: UnitInterval = Field(
        0.17, description="phase below which a command waits one more cycle, cycles"
    )
    start_late: UnitInterval = Field(
        0.73, description="probability that a run's first command waits one more cycle"
    )
    late_share: tuple[Positive, Positive] | None = Field(
        None,
        description="[a, b]: each run's share of late cycles ~ Beta(a, b); "
        "null: late below late_window",
    )
    late_spell: tuple[Annotated[float, Field(ge=1.0)], NonNegative] | None = Field(
        None,
        description="[median, sigma]: each run's mean late spell, cycles, log-normal "
        "(with late_share; null: cycles late independently)",
    )
    late_cycles: tuple[Annotated[int, Field(ge=0, le=MAX_TIMING_CYCLE)], ...] | None = Field(
        None,
        max_length=MAX_TIMING_CYCLE,
        description="packet cycles (0 = the first) whose command is one cycle late; "
        "null: drawn from the phase",
    )

    @model_serializer(mode="wrap")
    def _without_unset_spread(self, handler: Any) -> Any:
        """late_share and late_spell written only when set: a file without them dumps (and
        hashes) as it did before they existed."""
        out = handler(self)
        for key in ("late_share", "late_spell"):
            if out.get(key, 0) is None:
                del out[key]
        return out

    @model_validator(mode="after")
    def _ordered(self) -> FirmwareTiming:
        if self.phase[0] > self.phase[1]:
            raise ValueError("phase: needs low <= high")
        if self.late_spell is not None and self.late_share is None:
            raise ValueError("late_spell: needs late_share")
        return self


# Presets of the firmware section: `preset: NAME` fills every key the file does not give.
# amrisim: fitted to recordings of AMRISim's PowerBot (data/amrisim, `afvsc identify`);
# powerbot: a physical drive, the same caps and default ramps with a reversal ramped
# through zero and the PD loop and body dynamics under the set-points.
FIRMWARE_PRESETS: dict[str, dict[str, Any]] = {
    "amrisim": {
        "drive": "kinematic",
        "reversal": "at_once_to_negative",
        "snap": (0.01, 0.05),
        "max_v": 2.0,
        "max_omega": 1.7454,
        "trans_accel": 0.3,
        "trans_decel": 0.6,
        "rot_accel": 1.7453,
        "rot_decel": 1.7453,
        "timing": {  # fitted to the closed-loop laps (`afvsc identify --timing-only`)
            "phase": (0.0, 1.0),
            "phase_walk": 0.01,
            "late_window": 0.3,
            "start_late": 1.0,
            "late_share": (0.88, 1.12),
            "late_spell": (9.42, 0.8),
        },
    },
    "powerbot": {
        "drive": "dynamic",
        "reversal": "ramp",
        "snap": (0.0, 0.0),
        "max_v": 2.0,
        "max_omega": 1.7454,
        "trans_accel": 0.3,
        "trans_decel": 0.6,
        "rot_accel": 1.7453,
        "rot_decel": 1.7453,
        "timing": {"phase": (0.0, 1.0), "phase_walk": 0.0, "late_window": 0.0, "start_late": 0.0},
    },
}


class Firmware(Model):
    """The robot controller's velocity handling between a client's commands and the wheels.

    Each cycle the firmware caps the commanded velocities, moves its set-points toward them
    (accelerations while speeding up, decelerations while slowing down, `reversal` for a
    command of the opposite sign, `snap` for a change between nearly equal magnitudes),
    and drives the robot: `kinematic` executes the set-points exactly, one forward-Euler
    step per packet cycle (AMRISim moves its robot so); `dynamic` ramps every dt under the
    PD loop and body dynamics of `velocity_loop`, torques saturated (a physical drive).
    `preset` fills the keys not given (FIRMWARE_PRESETS; default amrisim, docs/realistic.md).
    """

    preset: Literal["amrisim", "powerbot"] = Field(
        "amrisim", description="named set of the values below; keys given in the file win"
    )
    drive: Literal["kinematic", "dynamic"] = Field(
        "kinematic", description="set-points executed exactly per cycle, or PD loop + dynamics"
    )
    reversal: Literal["at_once", "ramp", "at_once_to_negative"] = Field(
        "at_once_to_negative",
        description="a command of the opposite sign: taken at once; ramped through zero "
        "(deceleration to zero, then acceleration); or at once from positive to negative "
        "and ramped at the deceleration from negative to positive (AMRISim)",
    )
    snap: tuple[NonNegative, NonNegative] = Field(
        (0.01, 0.05),
        description="[m/s, rad/s]: a command whose magnitude is within this of the "
        "set-point's is taken at once",
    )
    max_v: Positive = Field(2.0, le=10.0, description="set-point cap, m/s")
    max_omega: Positive = Field(1.7454, le=20.0, description="set-point cap, rad/s (100 deg/s)")
    trans_accel: Positive = Field(0.3, description="set-point ramp speeding up, m/s^2")
    trans_decel: Positive = Field(0.6, description="set-point ramp slowing down, m/s^2")
    rot_accel: Positive = Field(1.7453, description="rad/s^2")
    rot_decel: Positive = Field(1.7453, description="rad/s^2")
    timing: FirmwareTiming = FirmwareTiming()
    velocity_loop: DynamicPlant = DynamicPlant(saturate_torque=True)
    odometry: Odometry = Odometry()

    @model_validator(mode="before")
    @classmethod
    def _fill_preset(cls, data: Any) -> Any:
        if isinstance(data, dict):
            preset = data.get("preset", "amrisim")
            if isinstance(preset, str) and preset in FIRMWARE_PRESETS:
                out = {**FIRMWARE_PRESETS[preset], **data}
                timing = data.get("timing")
                if isinstance(timing, dict):  # a partial timing keeps the preset's other keys
                    own = dict(FIRMWARE_PRESETS[preset]["timing"])
                    if "late_window" in timing and "late_share" not in timing:
                        own.pop("late_share", None)  # a late window given means the phase rule
                        own.pop("late_spell", None)
                    out["timing"] = {**own, **timing}
                return out
        return data


def firmware_for(model: str, preset: str = "amrisim") -> Firmware:
    """The firmware section of a preset on robot `model` (its caps, ramps and SIP units)."""
    m = known_model(model)
    data = {"preset": preset}
    return Firmware.model_validate(with_model_firmware(data, m) if m is not None else data)


ACCELERATION_KEYS = ("trans_accel", "trans_decel", "rot_accel", "rot_decel")


class RobotSettings(Model):
    """What the client sets on the robot: `afvsc run-robot` sends it, and the realistic
    scenario simulates the same (one source of truth for both), SI units.

    Commands are capped at max_v / max_omega (and never above the robot's own caps) before
    they leave as VEL in whole mm/s and RVEL in whole deg/s; each acceleration is sent as
    SETA / SETRA (whole mm/s^2, deg/s^2), null = not sent, the robot keeps its own ramp.
    """

    max_v: Positive = Field(0.8, description="cap on |v| sent to the robot, m/s")
    max_omega: Positive = Field(1.5, description="cap on |omega| sent to the robot, rad/s")
    trans_accel: Positive | None = Field(
        1.0, le=5.0, description="SETA acceleration, m/s^2 (null: not sent)"
    )
    trans_decel: Positive | None = Field(
        1.0, le=5.0, description="SETA deceleration, m/s^2 (null: not sent)"
    )
    rot_accel: Positive | None = Field(
        5.0, le=10.0, description="SETRA acceleration, rad/s^2 (null: not sent)"
    )
    rot_decel: Positive | None = Field(
        5.0, le=10.0, description="SETRA deceleration, rad/s^2 (null: not sent)"
    )

    def sent_accelerations(self) -> dict[str, float]:
        """The accelerations sent, as the protocol carries them (whole mm/s^2, deg/s^2)."""
        out: dict[str, float] = {}
        for key in ACCELERATION_KEYS:
            value = getattr(self, key)
            if value is not None:
                out[key] = (
                    _half_away(1000.0 * value) / 1000.0
                    if key.startswith("trans")
                    else math.radians(_half_away(math.degrees(value)))
                )
        return out


def _half_away(x: float) -> float:
    """Nearest whole number, halves away from zero (as every command, model/command_link)."""
    return math.copysign(math.floor(abs(x) + 0.5), x)


class Realistic(Model):
    """What sits between a client and a real PowerBot (scenario: realistic, Section 5.2).

    The control period and the command delay are `sampling.control_period` and
    `sampling.command_delay` (defaults 0.1 s, the packet cycle, and 1 cycle here).
    """

    firmware: Firmware = Firmware()
    quantise_commands: bool = Field(
        True,
        description="send VEL in whole mm/s and RVEL in whole deg/s, clamped to the caps",
    )
    feedback: Literal["odometry", "true_pose"] = Field(
        "odometry", description="what the controller sees: the reported odometry or the truth"
    )


# --- studies: optional sections read by `afvsc sweep` and `afvsc tune` -------------------


_BASE60 = "(YAML reads an unquoted 1:2:3 as a base-60 number: quote it)"


def _refuse_bare_numbers(v: Any, advice: str) -> Any:
    """A mapping of field paths whose values must not be plain numbers (an unquoted 1:2:3)."""
    for path, spec in (v or {}).items() if isinstance(v, dict) else ():
        if isinstance(spec, int | float):
            raise ValueError(f"{path}: {advice} {_BASE60}")
    return v


class GridRange(Model):
    """numpy.linspace(start, stop, count)."""

    start: float
    stop: float
    count: int = Field(ge=1)


class SweepSection(Model):
    """`afvsc sweep` defaults; the CLI's --set, --seeds and --controller add to them."""

    name: str | None = Field(
        None, max_length=100, pattern=r"^[A-Za-z0-9_.-]+$", description="output folder"
    )
    seeds: int | None = Field(None, ge=1, description="runs per grid point, seeds 0..N-1")
    controllers: list[str] | None = Field(None, description="controllers to run (default all)")
    set_: dict[str, list[Any] | GridRange | str] = Field(
        default_factory=dict,
        alias="set",
        description="field path -> a list of values, {start, stop, count}, or a quoted "
        "'start:stop:count' / 'v1,v2'",
    )
    draw: dict[str, str] = Field(
        default_factory=dict, description="field path -> 'uniform(a, b)' or 'normal(mu, sd)'"
    )

    @field_validator("set_", mode="before")
    @classmethod
    def _no_bare_numbers(cls, v: Any) -> Any:
        return _refuse_bare_numbers(v, "give a list of values or a quoted range")


class TuneSection(Model):
    """`afvsc tune` defaults; the CLI's options override them."""

    controller: str | None = None
    bounds: dict[str, tuple[float, float] | str] = Field(
        default_factory=dict, description="controller field path -> [low, high], e.g. k[0]: [0, 2]"
    )
    chattering_weight: NonNegative = Field(0.0, description="W of the objective (docs/studies.md)")
    within_limits: bool = Field(False, description="penalise commands beyond the robot's limits")
    maxiter: int = Field(30, ge=1, description="generations of differential evolution")
    popsize: int = Field(15, ge=1, description="population = popsize x number of gains")
    seed: int = Field(0, ge=0)
    seeds: int = Field(1, ge=1, description="score each candidate over disturbances.seed 0..N-1")

    @field_validator("bounds", mode="before")
    @classmethod
    def _no_bare_numbers(cls, v: Any) -> Any:
        return _refuse_bare_numbers(v, "give [low, high]")


# --- running on a robot (afvsc run-robot) ---------------------------------------------


class RunRobot(Model):
    """Safety and link settings of `afvsc run-robot`; what it sets on the robot (caps,
    SETA/SETRA) is `robot_settings`, shared with the realistic scenario."""

    max_position_error: Positive = Field(
        1.0, le=100.0, description="abort when xy_e exceeds this, m (not in --dry-run)"
    )
    # Timing: long enough for a few SIP cycles (100 ms), short enough that a robot whose
    # link has gone is stopped while it is still near where it was (docs/robot-safety.md).
    link_timeout: float = Field(
        1.0, ge=0.2, le=10.0, description="abort after this long without a valid SIP, s"
    )
    sync_timeout: float = Field(
        1.0, ge=0.05, le=10.0, description="wait per sync packet, s (ARIA: 1 s)"
    )
    sync_attempts: int = Field(5, ge=1, le=50, description="unanswered syncs before giving up")
    baud: int | None = Field(
        None, gt=0, le=4_000_000, description="serial baud rate; default the model's (ARIA: 9600)"
    )
    # the robot's own alarms (SIP flags, docs/robot.md): which end a run, after how many SIPs
    stop_on_alarms: list[Literal["motors_off", "estop", "stall", "bumper"]] = Field(
        ["motors_off", "estop", "stall", "bumper"],
        max_length=4,
        description="robot alarms that end the run (motors_off is not counted in --dry-run)",
    )
    alarm_sips: int = Field(
        2, ge=1, le=50, description="SIPs in a row that must show an alarm before the run ends"
    )


_LEGACY_RUN_ROBOT_KEYS = ("max_v", "max_omega", *ACCELERATION_KEYS)


# --- the experiment --------------------------------------------------------------------


class Experiment(Model):
    """One experiment: a trajectory, a robot and plant, a scenario and its controllers."""

    name: str = Field(min_length=1, max_length=100, pattern=NAME_PATTERN)
    trajectory: Trajectory = EightTrajectory()
    sampling: Sampling = Sampling()
    robot: Robot = Robot()
    plant: Plant = Field(
        DynamicPlant(), description="the ideal scenario's plant (realistic: realistic.firmware)"
    )
    scenario: Literal["ideal", "realistic"] = "ideal"
    realistic: Realistic = Realistic()
    disturbances: Disturbances = Disturbances()
    controllers: list[Controller] = Field(min_length=1)
    sweep: SweepSection | None = Field(None, exclude=True, description="afvsc sweep defaults")
    tune: TuneSection | None = Field(None, exclude=True, description="afvsc tune defaults")
    robot_settings: RobotSettings = Field(RobotSettings(), validate_default=True)
    run_robot: RunRobot = RunRobot()

    @model_validator(mode="before")
    @classmethod
    def _model_firmware(cls, data: Any) -> Any:
        """robot.model's caps, ramps and SIP units under realistic.firmware's missing keys."""
        return with_model_defaults(data)

    @model_validator(mode="before")
    @classmethod
    def _legacy_run_robot(cls, data: Any) -> Any:
        """Older files kept the caps and SETA/SETRA in run_robot: move them across."""
        if not isinstance(data, dict) or not isinstance(data.get("run_robot"), dict):
            return data
        rr = dict(data["run_robot"])
        moved = {k: rr.pop(k) for k in _LEGACY_RUN_ROBOT_KEYS if k in rr}
        if not moved:
            return data
        if "robot_settings" in data:
            raise ValueError(
                f"run_robot.{next(iter(moved))}: the caps and accelerations belong in "
                "robot_settings (give them once)"
            )
        return {**data, "run_robot": rr, "robot_settings": moved}

    @field_validator("controllers")
    @classmethod
    def _unique_names(cls, v: list[Any]) -> list[Any]:
        names = [c.name for c in v]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"controller names must be unique, repeated: {', '.join(dup)}")
        return v

    @field_validator("robot_settings")
    @classmethod
    def _below_robot_maxima(cls, v: RobotSettings, info: ValidationInfo) -> RobotSettings:
        robot = info.data.get("robot")
        if robot is None:
            return v
        for key, cap, unit in (
            ("max_v", "max_linear_velocity", "m/s"),
            ("max_omega", "max_angular_velocity", "rad/s"),
        ):
            if getattr(v, key) > getattr(robot, cap):
                raise ValueError(
                    f"{key} = {getattr(v, key):g} {unit} is above robot.{cap} = "
                    f"{getattr(robot, cap):g} {unit}"
                )
        return v

    @model_validator(mode="after")
    def _consistent(self) -> Experiment:
        if self.sampling.control_period is None:
            try:
                check_control_period(self.sampling.dt, self.sampling.duration, self.control_period)
            except ValueError as exc:
                raise ValueError(f"sampling: {exc} (the {self.scenario} default)") from None
        if self.scenario == "ideal" and isinstance(self.plant, KinematicPlant):
            needs = self.disturbances.dynamic_fields
            if needs:
                raise ValueError(
                    f"disturbances.{needs[0]}: the kinematic plant has no dynamics "
                    "(use plant kind: dynamic or scenario: realistic)"
                )
        if self.scenario == "realistic" and self.realistic.firmware.drive == "kinematic":
            if self.realistic.firmware.odometry.heading_random_walk:
                raise ValueError(
                    "realistic.firmware.odometry.heading_random_walk: the kinematic drive "
                    "reports its true pose (no odometric drift; use drive: dynamic)"
                )
            needs = self.disturbances.dynamic_fields
            if needs:
                raise ValueError(
                    f"disturbances.{needs[0]}: the kinematic drive of realistic.firmware has "
                    "no dynamics (use drive: dynamic, e.g. preset: powerbot)"
                )
        return self

    @property
    def firmware(self) -> Firmware:
        """The realistic scenario's firmware as the run sets it up: its own ramps replaced by
        the SETA/SETRA accelerations robot_settings sends (as the protocol carries them)."""
        fw = self.realistic.firmware
        sent = self.robot_settings.sent_accelerations()
        return fw.model_copy(update=sent) if sent else fw

    def command_caps(self, robot_caps: tuple[float, float] | None = None) -> tuple[float, float]:
        """Caps on the commands sent: robot_settings', never above the firmware's own (or
        `robot_caps`, what a real robot reports, in run-robot)."""
        rs = self.robot_settings
        if robot_caps is None:
            robot_caps = (self.realistic.firmware.max_v, self.realistic.firmware.max_omega)
        return min(rs.max_v, robot_caps[0]), min(rs.max_omega, robot_caps[1])

    @property
    def control_period(self) -> float:
        """The controller's sample period (sampling.control_period or the scenario's)."""
        if self.sampling.control_period is not None:
            return self.sampling.control_period
        return PACKET_CYCLE if self.scenario == "realistic" else self.sampling.dt

    @property
    def command_delay(self) -> int:
        """Whole control periods between computing a command and applying it."""
        if self.sampling.command_delay is not None:
            return self.sampling.command_delay
        return TRANSPORT_DELAY if self.scenario == "realistic" else 0

    @property
    def substeps(self) -> int:
        """Integration steps per control period."""
        return int(round(self.control_period / self.sampling.dt))

    @property
    def control_steps(self) -> int:
        """Control periods of the run, one output row each."""
        return self.sampling.steps // self.substeps

    @property
    def command_limits(self) -> tuple[float, float]:
        """|v_c|, |omega_c| beyond which a command saturates: the caps on the commands sent
        (`command_caps` in whole mm/s and deg/s, as run-robot applies them) in the realistic
        scenario, Table 6's maxima in the ideal one (where nothing clips them)."""
        if self.scenario == "ideal":
            return self.robot.max_linear_velocity, self.robot.max_angular_velocity
        cap_v, cap_omega = self.command_caps()
        if not self.realistic.quantise_commands:
            return cap_v, cap_omega
        deg = 180.0 / math.pi  # as model/command_link.py
        return math.floor(cap_v * 1000.0) / 1000.0, math.floor(cap_omega * deg) / deg

    def controller(self, name: str) -> Any:
        """The controller named `name`; ConfigError listing the configured ones if none."""
        for c in self.controllers:
            if c.name == name:
                return c
        known = ", ".join(c.name for c in self.controllers)
        raise ConfigError(f"no controller named {name!r} (configured: {known})")

    def for_controller(self, name: str, duration: float | None = None) -> Experiment:
        """This experiment reduced to one controller, with an optional new duration."""
        sampling = self.sampling
        if duration is not None:
            if not duration > 0:
                raise ConfigError(f"--duration: must be > 0, got {duration:g}")
            if duration > MAX_DURATION:
                raise ConfigError(f"--duration: must be <= {MAX_DURATION:g} s, got {duration:g}")
            try:
                sampling = Sampling(**{**sampling.model_dump(), "duration": duration})
                check_control_period(sampling.dt, duration, self.control_period)
            except (ValidationError, ValueError):
                raise ConfigError(
                    f"--duration: {duration:g} s is not a whole number of dt = {sampling.dt:g} s"
                    f" and of control periods ({self.control_period:g} s)"
                ) from None
        return self.model_copy(
            update={"controllers": [self.controller(name)], "sampling": sampling}
        )

    def as_dict(self) -> dict[str, Any]:
        """The experiment as plain data (JSON types, the file's key names)."""
        return self.model_dump(mode="json", by_alias=True)

    def sha256(self) -> str:
        """Digest of as_dict(): summary.json's config_sha256."""
        blob = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()


# --- loading and error messages --------------------------------------------------------

_MESSAGES = {
    "greater_than": "must be > {gt}",
    "greater_than_equal": "must be >= {ge}",
    "less_than": "must be < {lt}",
    "less_than_equal": "must be <= {le}",
    "extra_forbidden": "unknown key",
    "missing": "required field is missing",
    "too_short": "needs at least {min_length} item(s)",
    "too_long": "takes at most {max_length} item(s), got {actual_length}",
    "float_parsing": "must be a number",
    "finite_number": "must be a finite number",
    "string_too_long": "at most {max_length} characters",
    "float_type": "must be a number",
    "int_parsing": "must be a whole number",
    "int_type": "must be a whole number",
    "int_from_float": "must be a whole number",
    "string_type": "must be a string",
    "bool_parsing": "must be true or false",
    "bool_type": "must be true or false",
    "tuple_type": "must be a list",
    "list_type": "must be a list",
    "model_type": "must be a mapping",
    "model_attributes_type": "must be a mapping",
    "dict_type": "must be a mapping",
    "union_tag_invalid": "unknown kind {tag!r} (expected one of {expected_tags})",
    "union_tag_not_found": "required field is missing (it selects the section's kind)",
}
# the scalar types pydantic names as union members in an error's location
_TYPE_LABELS = {"str", "int", "float", "bool", "none", "any"}


def _is_label(key: Any) -> bool:
    """A union member's name in an error location ('list[any]', 'GridRange', 'str'), which
    is not a key of the file."""
    return isinstance(key, str) and ("[" in key or key[:1].isupper() or key in _TYPE_LABELS)


def _field_path(loc: tuple[Any, ...], data: Any) -> str:
    """Format a pydantic location as `controllers[1].lambda[2]`, skipping union tags."""
    parts: list[str] = []
    node = data
    for i, key in enumerate(loc):
        last = i == len(loc) - 1
        if isinstance(key, int):
            parts.append(f"[{key}]")
            node = node[key] if isinstance(node, list | tuple) and key < len(node) else None
        elif isinstance(node, dict) and key in node:
            parts.append(f".{key}" if parts else str(key))
            node = node[key]
        elif _is_label(key) or (not last and isinstance(node, dict)):
            continue  # a union member or discriminated-union tag, not a key of the file
        else:
            parts.append(f".{key}" if parts else str(key))
            node = None
    return "".join(parts) or "(top level)"


MAX_MESSAGE = 200  # characters: a value quoted in a message (a huge string) is cut here


def _short(text: str) -> str:
    return text if len(text) <= MAX_MESSAGE else f"{text[:MAX_MESSAGE]}... ({len(text)} characters)"


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxstring, _REPR.maxother = 3, MAX_MESSAGE, MAX_MESSAGE


def _value(value: Any) -> str:
    """A value quoted in a message: repr, but a bounded one for lists and mappings (a YAML
    alias can make a few bytes stand for billions of values)."""
    if isinstance(value, list | tuple | dict | set):
        return _short(_REPR.repr(value))
    return _short(repr(value))


MAX_VALUES = 1_000_000  # values a file may expand to, aliases counted each time they are used


def check_expanded_size(data: Any, source: str) -> None:
    """ConfigError when the YAML's aliases make `data` stand for more than MAX_VALUES values
    or refer to themselves; linear in the file's own (unexpanded) size."""
    sizes: dict[int, int] = {}
    busy: set[int] = set()

    def size(node: Any) -> int:
        if not isinstance(node, list | dict):
            return 1
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in busy:
            raise ConfigError(f"{source}: a YAML alias refers to the value that holds it")
        busy.add(key)
        items = list(node.keys()) + list(node.values()) if isinstance(node, dict) else node
        total = 1
        for item in items:
            total += size(item)
            if total > MAX_VALUES:
                raise ConfigError(
                    f"{source}: the YAML expands to more than {MAX_VALUES} values (aliases "
                    "used over and over?)"
                )
        busy.discard(key)
        sizes[key] = total
        return total

    try:
        size(data)
    except RecursionError:
        raise ConfigError(f"{source}: the YAML is nested too deeply") from None


def _form(label: str) -> str:
    """'list[any]' -> 'a list', 'tuple[float, float]' -> 'a list of 2 items', ..."""
    if label.startswith("tuple["):
        return f"a list of {label.count(',') + 1} items"
    if label.startswith(("list[", "set[")):
        return "a list"
    if label.startswith("dict[") or label[:1].isupper():
        return "a mapping"
    return {"str": "a string", "int": "a whole number", "float": "a number"}.get(label, label)


def _message(err: Any) -> str:
    if err["type"] == "string_pattern_mismatch" and err.get("ctx", {}).get("pattern") == (
        NAME_PATTERN
    ):
        return f"{_value(err['input'])} may hold only letters, digits, '_', '.' and '-'"
    if err["type"] == "literal_error":
        return f"must be {err['ctx']['expected']}, got {_value(err['input'])}"
    template = _MESSAGES.get(err["type"])
    if template and err["type"].endswith(("_type", "_parsing", "_from_float")):
        # what was given, e.g. `--set field=[2]` read as a one-element list
        template += f", got {_value(err.get('input')).replace('{', '{{').replace('}', '}}')}"
    if template:
        ctx = {k: str(v).replace("'", "") if k == "expected_tags" else
               _short(v) if isinstance(v, str) else v
               for k, v in err.get("ctx", {}).items()}  # fmt: skip
        try:
            return template.format(**ctx)
        except (KeyError, IndexError):
            pass
    return _short(str(err["msg"]).removeprefix("Value error, "))


def _first_error(errors: list[Any], data: Any) -> tuple[str, str]:
    """(field path, message) of the first error. Of a value that fits no member of a union,
    the member it was meant as (the one whose errors go deeper) speaks, else the forms."""
    first = errors[0]
    loc = tuple(first["loc"])
    labels = [i for i, k in enumerate(loc) if _is_label(k)]
    if first["type"] == "union_tag_invalid" or first["type"] == "union_tag_not_found":
        loc = (*loc, first["ctx"]["discriminator"].strip("'"))
    elif labels:
        at = labels[0]
        same = [e for e in errors if tuple(e["loc"][:at]) == loc[:at] and len(e["loc"]) > at]
        deeper = [e for e in same if len(e["loc"]) > at + 1]
        if not deeper:
            forms = list(dict.fromkeys(_form(str(e["loc"][at])) for e in same))
            text = ", ".join(forms[:-1]) + (" or " if len(forms) > 1 else "") + forms[-1]
            return _field_path(loc[:at], data), f"must be {text}"
        first, loc = deeper[0], tuple(deeper[0]["loc"])
    if first["type"] == "missing" and loc and isinstance(loc[-1], int):
        # a list too short for a fixed-length field: count its missing items
        gone = [
            e["loc"][-1] for e in errors if e["type"] == "missing" and e["loc"][:-1] == loc[:-1]
        ]
        return _field_path(loc[:-1], data), f"needs {max(gone) + 1} items, got {loc[-1]}"
    return _field_path(loc, data), _message(first)


def _counted(loc: tuple[Any, ...], kind: str, data: Any) -> str:
    """The field an error counts for: a union's alternatives and a short list's missing
    items are one error each."""
    labels = [i for i, k in enumerate(loc) if _is_label(k)]
    if labels:
        loc = loc[: labels[0]]
    elif kind == "missing" and loc and isinstance(loc[-1], int):
        loc = loc[:-1]
    return _field_path(loc, data)


def describe_validation_error(exc: ValidationError, data: Any, source: str) -> str:
    """One line: `source: field.path: message` for the first error (and a count of the rest)."""
    errors = exc.errors()
    fields = {_counted(tuple(e["loc"]), e["type"], data) for e in errors}
    more = f" (and {len(fields) - 1} more error(s))" if len(fields) > 1 else ""
    if not errors[0]["loc"]:  # a whole-experiment check names its fields in the message
        return _one_line(f"{source}: {_message(errors[0])}{more}")
    where, message = _first_error(errors, data)
    return _one_line(f"{source}: {where}: {message}{more}")


def _one_line(text: str) -> str:
    """Control characters (a newline in a key or a value) escaped: one line, always."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _validated(model: type[Model], data: Any, source: str) -> Any:
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(describe_validation_error(exc, data, source)) from None


def parse_experiment(data: Any, source: str) -> Experiment:
    check_expanded_size(data, source)
    if not isinstance(data, dict):
        raise ConfigError(
            f"{source}: the file must hold a mapping of keys, not {type(data).__name__}"
        )
    result: Experiment = _validated(Experiment, data, source)
    return result


MAX_FLOW_DEPTH = 64  # [ and { levels (a quoted bracket counts too: no experiment needs 64)


def _flow_depth(text: str) -> int:
    """The deepest nesting of [ and { in the text, in one pass."""
    depth = top = 0
    for ch in text:
        if ch in "[{":
            depth += 1
            top = max(top, depth)
        elif ch in "]}":
            depth = max(0, depth - 1)
    return top


def load_experiment(path: Path | str, settings: Sequence[str] = ()) -> Experiment:
    """Read and validate an experiment file, `--set PATH=VALUE` settings applied; every
    failure is a one-line ConfigError (config/plausibility.py: hints and warnings)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot be read: {exc}") from None
    if _flow_depth(text) > MAX_FLOW_DEPTH:  # the YAML parser slows with depth: refuse first
        raise ConfigError(f"{path}: the YAML is nested more than {MAX_FLOW_DEPTH} levels deep")
    try:
        data = yaml.safe_load(text)
    except RecursionError:
        raise ConfigError(f"{path}: the YAML is nested too deeply") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else str(path)
        raise ConfigError(f"{where}: YAML syntax error: {exc.problem or exc.context}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: YAML error: {exc}") from None
    check_expanded_size(data, str(path))  # before anything walks the data
    from .plausibility import checked_experiment

    return checked_experiment(data, str(path), settings)


def default_experiment_path() -> Path:
    """The paper's experiment (Section 5.1) as shipped inside the package, for commands run
    without a CONFIG; configs/eight.yaml is its editable copy (the two are kept equal)."""
    return Path(str(files("afvsc_cli").joinpath("data", "eight.yaml")))


def dump_experiment(experiment: Experiment) -> str:
    return yaml.safe_dump(experiment.as_dict(), sort_keys=False)


def json_schema() -> dict[str, Any]:
    return Experiment.model_json_schema(by_alias=True)
