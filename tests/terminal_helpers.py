"""Run afvsc on a real pseudo-terminal, as a user at a terminal sees it."""

from __future__ import annotations

import os
import pty
import select
import subprocess
import sys
import time


def on_a_terminal(*args, cwd=None, timeout=120, env=None):
    """Run afvsc with stdout and stderr on a new pseudo-terminal (in `env`, default this
    process's environment); return (code, output)."""
    main, child = pty.openpty()
    env = {**(os.environ if env is None else env), "COLUMNS": "100", "TERM": "xterm"}
    proc = subprocess.Popen([sys.executable, "-m", "afvsc_cli", *map(str, args)], stdin=child,
                            stdout=child, stderr=child, cwd=cwd, env=env)  # fmt: skip
    os.close(child)
    chunks, end = [], time.monotonic() + timeout
    while time.monotonic() < end:
        ready, _, _ = select.select([main], [], [], 0.2)
        if ready:
            try:
                data = os.read(main, 65536)
            except OSError:  # the child closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        elif proc.poll() is not None:
            break
    os.close(main)
    return proc.wait(10), b"".join(chunks).decode("utf-8", "replace")
