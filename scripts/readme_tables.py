"""Print the README's result tables (markdown) from fresh runs of the experiment files.

Run: python scripts/readme_tables.py [realistic|compare|disturbances|windup|sweep]...
Every number is measured here; nothing is typed into the README by hand.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from afvsc_cli.config import Experiment, load_experiment
from afvsc_cli.errors import SimulationError
from afvsc_cli.paper import paper_rms
from afvsc_cli.sim.simulator import simulate

ROOT = Path(__file__).resolve().parents[1]


def _load(name: str) -> Experiment:
    return load_experiment(ROOT / "configs" / name)


def _with(exp: Experiment, **changes: Any) -> Experiment:
    """A copy with nested changes, e.g. scenario="ideal" or disturbances={...}."""
    return Experiment.model_validate(_merge(exp.as_dict(), changes))


def _merge(a: Any, b: Any) -> Any:
    if isinstance(a, dict) and isinstance(b, dict):
        return {**a, **{k: _merge(a.get(k), v) for k, v in b.items()}}
    return b


def _summaries(exp: Experiment) -> dict[str, dict[str, Any]]:
    """name -> summary; a run stopped by the singular region of (18) gives a summary whose
    numbers are None and whose `stopped` says when."""
    out: dict[str, dict[str, Any]] = {}
    for c in exp.controllers:
        try:
            out[c.name] = simulate(exp.for_controller(c.name)).summary()
        except SimulationError as exc:
            t = str(exc).split(" s,")[0].removeprefix("t=")
            out[c.name] = _Stopped(f"stopped at {float(t):.1f} s")
    return out


class _Stopped(dict[str, Any]):
    """Every metric of a run that stopped reads as its reason."""

    def __init__(self, reason: str) -> None:
        super().__init__()
        self.reason = reason

    def __missing__(self, key: str) -> str:
        return self.reason


def _f(x: Any, digits: int = 4) -> str:
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    if isinstance(x, bool):
        return "yes" if x else "no"
    return f"{x:.{digits}f}" if abs(x) < 100 else f"{x:.0f}"


def realistic() -> None:
    exp = _load("eight-realistic.yaml")
    ideal = _summaries(_with(exp, scenario="ideal", sampling={"control_period": None,
                                                               "command_delay": None}))  # fmt: skip
    print("| controller | xy_e [m] ideal / realistic (odometric) | theta_e [rad] ideal / "
          "realistic (odometric) | TV omega_c [rad/s²] | TV executed omega [rad/s²] | "
          "paper (Table 5) xy_e / theta_e |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for c in exp.controllers:
        s, i = _summaries(exp.for_controller(c.name))[c.name], ideal[c.name]
        paper = paper_rms("realistic", c.kind, exp.trajectory.kind)
        ref = f"{paper[1]:.4f} / {paper[2]:.4f}" if paper else "-"
        print(f"| {c.name} | {_f(i['rms_xy_e'])} / {_f(s['rms_xy_e'])} ({_f(s['rms_xy_e_odometric'])}) "
              f"| {_f(i['rms_theta_e'])} / {_f(s['rms_theta_e'])} ({_f(s['rms_theta_e_odometric'])}) "
              f"| {_f(s['chattering_omega_c'], 3)} | {_f(s['chattering_omega'], 3)} | {ref} |")  # fmt: skip


def compare() -> None:
    exp = _load("eight-compare.yaml")
    ideal = _summaries(_with(exp, scenario="ideal", sampling={"control_period": None,
                                                               "command_delay": None}))  # fmt: skip
    print("| controller | ideal xy_e / theta_e | realistic xy_e / theta_e | TV omega_c | "
          "HF share omega_c | sign changes omega_c /s | RMS v_c, omega_c | RMS tau_r |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    for name, s in _summaries(exp).items():
        i = ideal[name]
        print(f"| {name} | {_f(i['rms_xy_e'])} / {_f(i['rms_theta_e'])} "
              f"| {_f(s['rms_xy_e'])} / {_f(s['rms_theta_e'])} | {_f(s['chattering_omega_c'], 3)} "
              f"| {_f(s['hf_power_share_omega_c'], 3)} | {_f(s['sign_changes_omega_c_per_s'], 2)} "
              f"| {_f(s['rms_v_c'], 3)}, {_f(s['rms_omega_c'], 3)} | {_f(s['rms_tau_r'], 2)} |")  # fmt: skip


DISTURBANCES: list[tuple[str, dict[str, Any]]] = [
    ("none", {}),
    ("payload 100 kg", {"payload_mass": 100.0}),
    ("inertia x2", {"inertia_factor": 2.0}),
    ("slip 5% right wheel", {"slip": [0.05, 0.0]}),
    ("tau_p step 150 N, 20 N m", {"torque": {"step": {"amplitude": [150.0, 20.0]}}}),
    ("tau_p noise 150 N, 20 N m, 2 Hz", {"torque": {"noise": {"std": [150.0, 20.0]}}}),
    ("velocity noise 0.05 m/s, 0.1 rad/s", {"velocity_noise": [0.05, 0.1]}),
]


def disturbances() -> None:
    exp = _load("eight-compare.yaml")
    names = [c.name for c in exp.controllers]
    print("| realistic, xy_e [m] (true) | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for label, d in DISTURBANCES:
        s = _summaries(_with(exp, disturbances=d))
        print(f"| {label} | " + " | ".join(_f(s[n]["rms_xy_e"]) for n in names) + " |")


def _settings(exp: Experiment) -> dict[str, Experiment]:
    """The windup settings: the realistic scenario, the same with only velocity limits (the
    set-point ramps lifted), the kinematic plant at 100 ms with one cycle of delay and no
    limits, and the ideal scenario."""
    fast = {k: 100.0 for k in ("trans_accel", "trans_decel", "rot_accel", "rot_decel")}
    kinematic = _with(exp, scenario="ideal")
    kinematic = Experiment.model_validate(kinematic.as_dict() | {"plant": {"kind": "kinematic"}})
    return {
        "realistic": exp,
        "velocity limits only": _with(exp, realistic={"firmware": fast}),
        "kinematic, 100 ms, delay 1": kinematic,
        "ideal": _with(exp, scenario="ideal", sampling={"control_period": None,
                                                         "command_delay": None}),
    }  # fmt: skip


def windup() -> None:
    settings = {k: _summaries(e) for k, e in _settings(_load("eight-windup.yaml")).items()}
    for label, runs in settings.items():
        print(f"\n{label}:\n")
        print("| controller | xy_e [m] | theta_e [rad] | TV omega_c | max abs beta | "
              "omega_c saturated [s] | min abs(Lambda2 x_e + Lambda3) |")  # fmt: skip
        print("|---|---|---|---|---|---|---|")
        vsc = runs["vsc"]
        for name, r in runs.items():
            ratio = "" if name == "vsc" or isinstance(r, _Stopped) else (
                f" ({r['chattering_omega_c'] / vsc['chattering_omega_c']:.3f} of VSC's)")  # fmt: skip
            print(f"| {name} | {_f(r['rms_xy_e'])} | {_f(r['rms_theta_e'])} "
                  f"| {_f(r['chattering_omega_c'], 3)}{ratio} | {_f(r['max_abs_beta'], 3)} "
                  f"| {_f(r['saturated_time_omega_c'], 1)} | {_f(r['min_singular_margin'], 3)} |")  # fmt: skip


SWEEP: list[dict[str, Any]] = (
    [{"beta_max": b} for b in ([0.1, 0.3], [0.2, 0.6], [0.3, 0.3], [0.5, 0.5], [1.0, 1.0])]
    + [{"leakage": v} for v in (0.5, 1.0, 2.0, 5.0, 10.0)]
    + [{"conditional_integration": True}]
    + [{"dead_zone": z} for z in ([0.05, 0.08], [0.1, 0.16])]
)


def sweep() -> None:
    exp = _load("eight-windup.yaml")
    settings = _settings(exp)
    base = exp.controller("afvsc").model_dump(by_alias=True)
    vsc = {k: _summaries(e.for_controller("vsc"))["vsc"] for k, e in settings.items()}
    published = _summaries(settings["ideal"].for_controller("afvsc"))["afvsc"]
    print(
        "| AFVSC option | ideal: change of xy_e / theta_e RMS | realistic: theta_e (VSC "
        f"{vsc['realistic']['rms_theta_e']:.3f}), TV / VSC's, max abs beta | velocity limits "
        f"only: theta_e (VSC {vsc['velocity limits only']['rms_theta_e']:.3f}), TV / VSC's |"
    )
    print("|---|---|---|---|")
    for option in SWEEP:
        row = []
        for label in ("ideal", "realistic", "velocity limits only"):
            e = _with(settings[label], controllers=[base | option | {"name": "x"}])
            row.append(_summaries(e)["x"])
        i, a, b = row
        print(f"| {', '.join(f'{k} {v}' for k, v in option.items())} "
              f"| {i['rms_xy_e'] / published['rms_xy_e'] - 1:+.1%} / "
              f"{i['rms_theta_e'] / published['rms_theta_e'] - 1:+.1%} "
              f"| {a['rms_theta_e']:.3f}, {a['chattering_omega_c'] / vsc['realistic']['chattering_omega_c']:.3f}, "
              f"{a['max_abs_beta']:.3g} "
              f"| {b['rms_theta_e']:.3f}, "
              f"{b['chattering_omega_c'] / vsc['velocity limits only']['chattering_omega_c']:.3f} |")  # fmt: skip


def main() -> None:
    tables = {
        "realistic": realistic,
        "compare": compare,
        "disturbances": disturbances,
        "windup": windup,
        "sweep": sweep,
    }
    for name in sys.argv[1:] or list(tables):
        print(f"\n## {name}\n")
        tables[name]()


if __name__ == "__main__":
    main()
