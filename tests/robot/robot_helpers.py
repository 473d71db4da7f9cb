"""Subprocess and socket helpers for the robot tests: real ptys, real TCP, no mocks."""

from __future__ import annotations

import contextlib
import json
import select
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from afvsc_cli.sim.simulator import COLUMNS

ROOT = Path(__file__).resolve().parents[2]
EIGHT = ROOT / "configs" / "eight.yaml"


def afvsc_cmd(*args: object) -> list[str]:
    return [sys.executable, "-m", "afvsc_cli", *map(str, args)]


def run_afvsc(*args: object, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run(afvsc_cmd(*args), capture_output=True, text=True, timeout=timeout)


class Emulator:
    """`afvsc emulate-robot` in a subprocess; `where` is what it printed (pty path or URL)."""

    def __init__(self, tmp: Path, *args: str) -> None:
        tmp.mkdir(parents=True, exist_ok=True)
        self.log = tmp / "emulator.log"
        self.proc = subprocess.Popen(
            afvsc_cmd("emulate-robot", *args, "--log", self.log),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert self.proc.stdout is not None
        ready, _, _ = select.select([self.proc.stdout], [], [], 10)
        assert ready, "the emulator did not start"
        self.where = self.proc.stdout.readline().strip()
        assert self.where, self.proc.stderr.read() if self.proc.stderr else ""

    def lines(self) -> list[str]:
        """The logged commands without their time stamps."""
        text = self.log.read_text() if self.log.exists() else ""
        return [line.split(" ", 1)[1] for line in text.splitlines() if " " in line]

    def stop(self) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait(5)


@contextlib.contextmanager
def emulator(tmp: Path, *args: str) -> Iterator[Emulator]:
    emu = Emulator(tmp, *args)
    try:
        yield emu
    finally:
        emu.stop()


@contextlib.contextmanager
def fake_peer(serve: Callable[[socket.socket], None]) -> Iterator[str]:
    """A TCP server on 127.0.0.1 that hands each connection to `serve`; yields its URL."""
    server = socket.create_server(("127.0.0.1", 0))
    server.settimeout(0.2)
    done = threading.Event()

    def loop() -> None:
        while not done.is_set():
            try:
                conn, _ = server.accept()
            except TimeoutError:
                continue
            with conn:
                conn.settimeout(0.2)
                serve(conn)

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    finally:
        done.set()
        thread.join(5)
        server.close()


def recv_until_closed(conn: socket.socket, seconds: float, reply: Callable[[bytes], bytes]) -> None:
    """Answer every chunk received with reply(chunk) until the peer closes or time runs out."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            data = conn.recv(4096)
        except TimeoutError:
            continue
        except OSError:
            return
        if not data:
            return
        out = reply(data)
        if out:
            with contextlib.suppress(OSError):
                conn.sendall(out)


def config_with(tmp: Path, run_robot: str, name: str = "x.yaml") -> Path:
    """eight.yaml with a run_robot section (YAML text, indented two spaces)."""
    path = tmp / name
    path.write_text(EIGHT.read_text() + "run_robot:\n" + run_robot)
    return path


def wait_for_rows(csv: Path, rows: int, timeout: float = 20) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if csv.exists() and csv.read_text().count("\n") > rows:
            return
        time.sleep(0.05)
    raise AssertionError(f"{csv}: fewer than {rows} rows after {timeout} s")


def check_run_folder(run: Path) -> tuple[dict, list[str], np.ndarray]:
    """What `afvsc report` requires: every column, complete rows, RMS matching the CSV."""
    summary = json.loads((run / "summary.json").read_text())
    text = (run / "timeseries.csv").read_text()
    assert text.endswith("\n")
    header, *body = text.splitlines()
    columns = header.split(",")
    assert columns[: len(COLUMNS)] == list(COLUMNS)
    assert len(set(columns)) == len(columns)
    data = np.array([[float(v) for v in line.split(",")] for line in body], ndmin=2)
    assert data.shape == (summary["steps"], len(columns))
    for key, col in (("rms_xy_e", "xy_e"), ("rms_theta_e", "theta_e")):
        values = data[:, columns.index(col)]
        assert summary[key] == pytest.approx(np.sqrt(np.mean(values**2)), rel=1e-6)
    return summary, columns, data
