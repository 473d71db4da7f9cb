"""One robot run from port to run folder: connect, set up, drive, stop safely, summarise.

Exit paths: the trajectory's end (completed), SIGINT/SIGTERM, tracking error above the
bound, no valid SIP for `link_timeout`, a lost link, any exception (aborted). Each sends
STOP, ENABLE 0 and CLOSE if the robot can still be reached, and keeps the rows so far.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from ..config import Experiment
from ..errors import ConfigError, ProtocolError
from ..sim.run_folders import run_dir, summary_document
from .client import Peer, handshake, open_session, safe_stop
from .control_loop import (
    NOMINAL_CYCLE,
    LoopResult,
    StopFlag,
    columns_for,
    control_loop,
    loop_summary,
    velocity_caps,
)
from .port import Link, open_port
from .protocol.sip import MODELS, ModelFactors, model_factors
from .run_log import RunLog

EXIT_COMPLETED = 0
EXIT_ABORTED = 1


class Interrupted(BaseException):
    """SIGINT/SIGTERM before the control loop (nothing is moving yet)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@dataclass(frozen=True)
class SessionOptions:
    port: str
    out: Path
    force: bool = False
    dry_run: bool = False
    baud: int | None = None


@dataclass
class SessionResult:
    path: Path
    summary: dict[str, Any]
    exit_code: int

    @property
    def status(self) -> str:
        return str(self.summary["status"])


@contextmanager
def stop_on_signals(flag: StopFlag) -> Iterator[Callable[[bool], None]]:
    """SIGINT/SIGTERM raise Interrupted until armed, then only set the flag.

    Yields `arm(bool)`. Outside the main thread no handler is installed.
    """
    armed = [False]

    def handler(signum: int, frame: Any) -> None:
        if not armed[0]:
            raise Interrupted(signum)
        if flag.signal is None:
            flag.signal, flag.name = signum, signal.Signals(signum).name

    def arm(on: bool) -> None:
        armed[0] = on

    if threading.current_thread() is not threading.main_thread():
        yield arm
        return
    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield arm
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def configured_factors(experiment: Experiment) -> ModelFactors:
    try:
        return model_factors(experiment.robot.model)
    except ProtocolError as exc:
        raise ConfigError(f"robot.model: {exc}") from None


def peer_factors(peer: Peer, configured: ModelFactors, warn: Callable[[str], None]) -> ModelFactors:
    """The reported subclass's factors (the robot's encoding wins); warn on a mismatch."""
    sub = peer.subclass.lower()
    if sub == configured.subclass:
        return configured
    if sub in MODELS:
        warn(f"the robot reports model {peer.subclass!r}, the configuration says "
             f"{configured.subclass!r}: decoding with {sub!r} factors")  # fmt: skip
        return MODELS[sub]
    warn(f"the robot reports model {peer.subclass!r}, not one we know: decoding with the "
         f"configured {configured.subclass!r} factors")  # fmt: skip
    return configured


class Drive(Protocol):
    """What one kind of robot run does between the set-up and the safe stop of run_session."""

    def folder(self, peer: Peer, scenario: str) -> Path: ...

    def columns(self) -> tuple[str, ...]: ...

    def caps(self, factors: ModelFactors, config: dict[str, Any]) -> tuple[float, float]: ...

    def loop(
        self, link: Link, factors: ModelFactors, caps: tuple[float, float], log: RunLog,
        stop: StopFlag, cycle: float,
    ) -> LoopResult: ...  # fmt: skip

    def summary(
        self, res: LoopResult, cycle: float, caps: tuple[float, float], scenario: str
    ) -> dict[str, Any]: ...


@dataclass(frozen=True)
class Tracking:
    """`afvsc run-robot`: the experiment's only controller tracks its reference."""

    experiment: Experiment
    opts: SessionOptions

    def folder(self, peer: Peer, scenario: str) -> Path:
        return run_dir(
            self.opts.out, self.experiment, self.experiment.controllers[0].name, scenario
        )

    def columns(self) -> tuple[str, ...]:
        return columns_for(self.experiment)

    def caps(self, factors: ModelFactors, config: dict[str, Any]) -> tuple[float, float]:
        return velocity_caps(self.experiment, factors, config)

    def loop(
        self, link: Link, factors: ModelFactors, caps: tuple[float, float], log: RunLog,
        stop: StopFlag, cycle: float,
    ) -> LoopResult:  # fmt: skip
        return control_loop(
            link, self.experiment, factors, caps, log, stop, cycle, self.opts.dry_run
        )

    def summary(
        self, res: LoopResult, cycle: float, caps: tuple[float, float], scenario: str
    ) -> dict[str, Any]:
        metrics = loop_summary(res, cycle, caps)
        return summary_document(self.experiment, metrics, res.status, scenario)


def run_session(
    experiment: Experiment,
    opts: SessionOptions,
    warn: Callable[[str], None],
    started: Callable[[Peer, str, Path], None] = lambda *_: None,
    drive: Drive | None = None,
) -> SessionResult:
    """Drive the robot on opts.port: by default (Tracking) with the experiment's only
    controller; every drive shares the connection, the set-up and every stop path."""
    drive = drive or Tracking(experiment, opts)
    configured = configured_factors(experiment)
    rr = experiment.run_robot
    link = Link(open_port(opts.port, opts.baud or rr.baud or configured.baud), opts.port)
    flag, factors, opened, stopped = StopFlag(), configured, False, False
    try:
        with stop_on_signals(flag) as arm:
            peer = handshake(link, rr.sync_timeout, rr.sync_attempts)
            peer = open_session(link, peer)
            opened = True
            factors = peer_factors(peer, configured, warn)
            scenario = "realistic" if peer.is_simulator else "experimental"
            path = drive.folder(peer, scenario)
            log = RunLog(path, experiment, drive.columns(), opts.force)
            started(peer, scenario, path)
            cycle = peer.sip_cycle or NOMINAL_CYCLE
            caps = drive.caps(factors, peer.config)
            arm(True)  # from here a signal only ends the loop: the stop below always runs
            wall = time.perf_counter()
            res = None
            try:
                res = drive.loop(link, factors, caps, log, flag, cycle)
            finally:
                moving = res is not None and not res.link_lost and not link.lost
                note = safe_stop(link, factors, wait=moving)
                stopped = True
                log.close()
            doc = drive.summary(res, cycle, caps, scenario)
            doc["wall_time_s"] = time.perf_counter() - wall
            doc.update(
                plant="robot",
                abort_reason=res.reason,
                dry_run=opts.dry_run,
                port=opts.port,
                peer=peer.as_dict(),
                conversion_model=factors.subclass,
                velocity_caps={"v": caps[0], "omega": caps[1]},
                stop=note or "STOP, ENABLE 0 and CLOSE sent",
                packets_received=link.parser.packets,
                sips_received=res.sips,
                checksum_errors=link.parser.checksum_errors,
                bad_counts=link.parser.bad_counts,
                bytes_received=link.bytes_in,
                bytes_discarded=link.parser.discarded,
            )
            log.finish(doc)
    finally:
        if opened and not stopped:
            safe_stop(link, factors, wait=False)
        link.close()
    if res.interrupted is not None:
        code = 128 + res.interrupted
    else:
        code = EXIT_COMPLETED if res.status == "completed" else EXIT_ABORTED
    return SessionResult(path, doc, code)
