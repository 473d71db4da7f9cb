"""`afvsc probe` against `afvsc emulate-robot` over a real pty and over TCP loopback: the
run folder `afvsc identify` reads, the commands as the robot received them, every stop path.

The whole schedule (52 s) and the chatter beside it keep the wall clock; the short probes
run on a clock PROBE_RATE times faster, emulator and client alike. What is checked is the
schedule sent, the log matching what the robot received and the drive's response (caps,
steps, rest), none of which needs the wall clock, but a client or emulator held off the
CPU reads or sends the SIPs it missed at once, and over the 2 s window the client measures
the SIP rate on, half a second of SIPs arriving together is refused as too many. That half
second is a pause of 0.1 s of wall clock at the tests' FAST rate (a loaded machine refused
the chatter and the translation steps so: 12.7 to 14.7 SIPs/s, the limit 12.5), 0.25 s at
PROBE_RATE (it refused the whole schedule so in two loaded runs of three), 0.5 s on the
wall clock. The short probes last 2 s at most: the rate is measured in them a few times
at most (once 1.8 s of SIPs are in)."""

import json
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from robot_helpers import (
    EIGHT,
    afvsc_cmd,
    clock_env,
    emulator,
    emulators,
    run_afvsc,
    stop_sequence,
    tcp_emulator_fixtures,
    wait_for_rows,
)

from afvsc_cli.robot.excitation import PARTS
from afvsc_cli.robot.probe import probe_dir

PROBE_RATE = 2.0  # the clock of every probe here (see above)
shared_tcp_emulator, tcp_emulator = tcp_emulator_fixtures(PROBE_RATE)
# what `afvsc identify` reads (the agreed probe format)
REQUIRED = ("t", "cmd_vel_mm_s", "cmd_rvel_deg_s", "x_mm", "y_mm", "th_rad", "lvel_mm_s",
            "rvel_mm_s", "v", "omega", "v_sent", "omega_sent")  # fmt: skip
EMULATOR_CAP = np.radians(100)  # the emulator's firmware caps omega at 1.74 rad/s (CONFIG 100)


def read_probe(folder):
    summary = json.loads((folder / "summary.json").read_text())
    text = (folder / "timeseries.csv").read_text()
    assert text.endswith("\n")
    header, *body = text.splitlines()
    columns = header.split(",")
    data = np.array([[float(v) for v in line.split(",")] for line in body], ndmin=2)
    return summary, {c: data[:, i] for i, c in enumerate(columns)}


def only_folder(out):
    folders = sorted((out / "eight" / "probe").iterdir())
    assert len(folders) == 1, folders
    return folders[0]


def sent(lines, name):
    return [int(line.split()[1]) for line in lines if line.startswith(name + " ")]


@pytest.fixture(scope="module")
def probes(tmp_path_factory):
    """The whole schedule over a pty and the chatter alone over TCP, both at once, on the
    wall clock. The whole schedule runs on the physical drive (preset powerbot): its random
    part retraces its path only where reversals are handled alike both ways (not on
    AMRISim's rule)."""
    tmp = tmp_path_factory.mktemp("probe")
    runs = {}
    specs = {"pty": (tmp / "p", ("--pty", "--preset", "powerbot")), "tcp": (tmp / "t", ("--tcp", "0"))}  # fmt: skip
    with emulators(specs, rate=1) as emus:
        clients = {
            kind: (emus[kind], subprocess.Popen(
                afvsc_cmd("probe", EIGHT, "--port", emus[kind].where, "--seed", seed, *extra,
                          "--out", tmp / kind),
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=clock_env(1)))
            for kind, seed, extra in (("pty", 3, ()), ("tcp", 5, ("--schedule", "chatter")))
        }  # fmt: skip
        for kind, (_, proc) in clients.items():
            out, err = proc.communicate(timeout=120)
            runs[kind] = {"code": proc.returncode, "stdout": out, "stderr": err, "out": tmp / kind}
        for kind, (emu, _) in clients.items():
            runs[kind]["lines"] = emu.lines_after_close()
    return runs


@pytest.mark.slow
def test_the_whole_schedule_over_a_pty(probes):
    r = probes["pty"]
    assert r["code"] == 0, r["stderr"]
    assert "completed: " in r["stdout"]
    folder = only_folder(r["out"])
    assert folder.name.endswith("-seed3")
    assert sorted(p.name for p in folder.iterdir()) == ["config.yaml", "summary.json", "timeseries.csv"]  # fmt: skip
    summary, col = read_probe(folder)
    assert all(c in col for c in REQUIRED)
    assert summary["source"] == "probe" and summary["plant"] == "robot"
    assert summary["status"] == "completed" and summary["schedule"]["parts"] == list(PARTS)
    assert abs(summary["steps"] - summary["schedule"]["cycles"]) <= 2
    assert len(col["t"]) == summary["steps"] and 40 < col["t"][-1] < 65
    assert summary["farthest_m"] < 1.5 and summary["stopped_at_rest"] is True
    assert summary["commands_sent"] == ["STOP", "ENABLE 0", "CLOSE"]
    assert summary["settings_sent"]["commands"][2:] == ["SETA 1000", "SETA -1000", "SETRA 286", "SETRA -286"]  # fmt: skip
    assert summary["settings_sent"]["trans_accel"] == 1.0
    ramps = summary["ramps_in_force"]  # every ramp sent: known, whatever came before
    assert ramps["trans_accel"] == {"value": 1.0, "source": "sent"}
    assert {r["source"] for r in ramps.values()} == {"sent"}
    # the commands in the log are the ones the robot received, in order
    lines = r["lines"]
    assert sent(lines, "VEL") == list(col["cmd_vel_mm_s"].astype(int))
    assert sent(lines, "RVEL") == list(col["cmd_rvel_deg_s"].astype(int))
    assert lines[-3:] == ["STOP", "ENABLE 0", "CLOSE 1"]
    assert np.allclose(col["v_sent"], col["cmd_vel_mm_s"] / 1000.0)
    # what the robot did: the rotation above its cap plateaus at the cap ...
    part = col["part"].astype(int)
    cap = part == PARTS.index("rotation-cap")
    asked = np.radians(col["cmd_rvel_deg_s"][cap]).max()
    assert asked > 1.2 * EMULATOR_CAP
    assert col["omega"][cap].max() == pytest.approx(EMULATOR_CAP, rel=0.02)
    # ... a rotation step is reached, the wheels agree with omega, and it ends at rest
    steps = part == PARTS.index("rotation-steps")
    top = np.radians(col["cmd_rvel_deg_s"][steps]).max()
    assert col["omega"][steps].max() == pytest.approx(top, rel=0.03)
    half = (col["rvel_mm_s"] - col["lvel_mm_s"]) / 2 * 0.00373
    assert np.abs(half - col["omega"]).max() < 0.02
    assert np.abs(col["v"][-5:]).max() < 0.01 and np.abs(col["omega"][-5:]).max() < 0.02
    # translation shows in the odometry: forward and back again
    away = np.hypot(col["x_mm"], col["y_mm"])
    assert away.max() > 300 and away[-1] < 300


@pytest.mark.slow
def test_chatter_alone_over_tcp(probes):
    r = probes["tcp"]
    assert r["code"] == 0, r["stderr"]
    summary, col = read_probe(only_folder(r["out"]))
    assert summary["schedule"]["parts"] == ["chatter"] and summary["status"] == "completed"
    w = col["cmd_rvel_deg_s"][col["cmd_rvel_deg_s"] != 0]
    assert len(w) >= 25 and np.all(w[1:] * w[:-1] < 0)
    assert sent(r["lines"], "RVEL") == list(col["cmd_rvel_deg_s"].astype(int))
    assert r["lines"][-3:] == ["STOP", "ENABLE 0", "CLOSE 1"]


def _started_probe(port: str, out: Path) -> tuple[subprocess.Popen[str], Path]:
    """`afvsc probe` on port, once its run folder exists: the process and its CSV."""
    client = subprocess.Popen(afvsc_cmd("probe", EIGHT, "--port", port, "--out", out),
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env=clock_env(PROBE_RATE))  # fmt: skip
    end = time.monotonic() + 10
    while not (out / "eight" / "probe").exists() and time.monotonic() < end:
        time.sleep(0.05)
    return client, only_folder(out) / "timeseries.csv"


def test_a_signal_stops_the_probe(tmp_path, tcp_emulator):
    client, csv = _started_probe(tcp_emulator.where, tmp_path / "out")
    wait_for_rows(csv, 15)
    client.send_signal(signal.SIGINT)
    _, err = client.communicate(timeout=15)
    lines = tcp_emulator.lines_after_close()
    assert client.returncode == 130, err
    assert "probe aborted: interrupted (SIGINT)" in err and "Traceback" not in err
    before, _ = stop_sequence(lines)  # STOP until at rest, ENABLE 0, CLOSE
    assert before[-2].startswith("VEL ") and before[-1].startswith("RVEL ")
    summary, col = read_probe(csv.parent)
    assert summary["status"] == "aborted" and len(col["t"]) == summary["steps"] >= 15


def test_leaving_the_area_stops_the_probe(tmp_path, tcp_emulator):
    r = run_afvsc("probe", EIGHT, "--port", tcp_emulator.where, "--schedule", "translation-steps",
                  "--max-distance", 0.2, "--out", tmp_path / "o", rate=PROBE_RATE)  # fmt: skip
    lines = tcp_emulator.lines_after_close()
    assert r.returncode == 1, r.stderr
    assert "farther than --max-distance 0.2 m" in r.stderr and len(r.stderr.splitlines()) == 1
    assert lines[-3:] == ["STOP", "ENABLE 0", "CLOSE 1"]
    summary, col = read_probe(only_folder(tmp_path / "o"))
    assert summary["status"] == "aborted" and 0.2 < summary["farthest_m"] < 0.3
    # nothing sent on the row that found it too far: it keeps the command in force
    assert np.isnan(col["latency"][-1]) and not np.isnan(col["latency"][-2])
    assert col["cmd_vel_mm_s"][-1] == col["cmd_vel_mm_s"][-2] > 0
    assert sent(lines, "VEL") == list(col["cmd_vel_mm_s"][:-1].astype(int))


def test_a_lost_link_ends_the_probe(tmp_path):
    with emulator(tmp_path, "--pty", rate=PROBE_RATE) as emu:
        client, csv = _started_probe(emu.where, tmp_path / "out")
        wait_for_rows(csv, 8)
        emu.proc.kill()
        _, err = client.communicate(timeout=15)
    assert client.returncode == 1 and "link lost" in err and "Traceback" not in err, err
    summary, _ = read_probe(csv.parent)
    assert summary["status"] == "aborted" and summary["steps"] >= 8


def test_bad_schedule_is_refused_before_connecting(tmp_path):
    r = run_afvsc("probe", EIGHT, "--port", "/dev/nonexistent", "--schedule", "spin", "--out", tmp_path / "o")  # fmt: skip
    assert r.returncode == 2 and "--schedule: unknown part 'spin'" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()


def test_an_unwritable_out_is_refused_before_connecting(tmp_path):
    # /proc refuses new folders even to root; port 1 on loopback refuses connections, so a
    # probe that tried the port first would say so instead
    r = run_afvsc("probe", EIGHT, "--port", "tcp://127.0.0.1:1", "--out", "/proc/afvsc-x")
    assert r.returncode == 2
    assert r.stderr.strip().startswith("afvsc: --out /proc/afvsc-x: cannot write in /proc")
    assert "connection refused" not in r.stderr


def test_probe_folders_never_collide(tmp_path):
    from afvsc_cli.config import load_experiment

    experiment = load_experiment(EIGHT)
    first = probe_dir(tmp_path, experiment, 1, stamp="20260101T000000Z")
    first.mkdir(parents=True)
    second = probe_dir(tmp_path, experiment, 1, stamp="20260101T000000Z")
    assert first.name == "20260101T000000Z-seed1" and second.name == "20260101T000000Z-seed1-2"
    assert probe_dir(tmp_path, experiment, 2, stamp="20260101T000000Z").name.endswith("-seed2")
