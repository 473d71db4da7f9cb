import json
import math
from pathlib import Path

import pytest

from afvsc_cli.config import json_schema, load_experiment
from afvsc_cli.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
BASE = (ROOT / "configs" / "eight.yaml").read_text()


def _load(tmp_path, text):
    p = tmp_path / "x.yaml"
    p.write_text(text)
    return p, lambda: load_experiment(p)


def test_eight_yaml_holds_the_paper_values(eight):
    vsc, afvsc = eight.controllers
    assert vsc.lambda_ == afvsc.lambda_ == (1.5, 6.0, 1.0)  # Table 2
    assert vsc.k == afvsc.k == (0.1, 0.1) and vsc.g == (0.1, 0.3)  # Table 3
    assert afvsc.breakpoints.sigma2 == (-0.5, -0.33, -0.16, 0.0, 0.16, 0.33, 0.5)  # Table 1
    assert eight.plant.kp_v == 40.0 and eight.plant.kd_omega == 20.0 and eight.plant.eta_v == 1.0
    assert eight.trajectory.initial_error == pytest.approx((0.15, 0.2, math.pi / 6))
    assert eight.sampling.dt == 0.005 and eight.sampling.steps == 10000


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("lambda: [1.5, 6.0, 1.0]   # Table 2\n    k: [0.1, 0.1]             # Table 3\n    adaptation",
         "lambda: [1.5, 6.0, 0.0]\n    k: [0.1, 0.1]\n    adaptation", r"controllers\[1\]\.lambda\[2\]: must be > 0"),
        ("  dt: 0.005", "  dt: -1", r"sampling\.dt: must be >= 1e-06"),
        ("  mass: 120.0", "  mas: 120.0", r"robot\.mas: unknown key"),
        ("  kp_v: 40.0", "  kp_v: fast", r"plant\.kp_v: must be a number"),
        ("    g: [0.1, 0.3]", "    g: [0.1, -0.3]", r"controllers\[0\]\.g\[1\]: must be >= 0"),
        ("      sigma1: [-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3]",
         "      sigma1: [-0.3, -0.1, -0.2, 0.0, 0.1, 0.2, 0.3]",
         r"controllers\[1\]\.breakpoints\.sigma1: breakpoints must be strictly increasing"),
        ("kind: vsc", "kind: pid", r"controllers\[0\]"),
        ("  - name: afvsc", "  - name: vsc", r"controllers: controller names must be unique"),
        ("  duration: 50.0", "  duration: 50.0012", r"sampling: duration must be a whole number"),
    ],
)  # fmt: skip
def test_bad_values_name_file_and_field(tmp_path, old, new, message):
    assert old in BASE
    p, load = _load(tmp_path, BASE.replace(old, new, 1))
    with pytest.raises(ConfigError, match=rf"^{p}: {message}"):
        load()


def test_yaml_syntax_error_gives_line_and_column(tmp_path):
    p, load = _load(tmp_path, "name: eight\ncontrollers: [\n  {name: a, kind: vsc\n")
    with pytest.raises(ConfigError, match=rf"^{p}:\d+:\d+: YAML syntax error"):
        load()


def test_missing_file_and_non_mapping(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_experiment(tmp_path / "absent.yaml")
    _, load = _load(tmp_path, "- 1\n- 2\n")
    with pytest.raises(ConfigError, match="must hold a mapping"):
        load()


def test_angles_accept_multiples_of_pi(tmp_path):
    _, load = _load(tmp_path, BASE.replace("[0.15, 0.2, pi/6]", "[0.15, 0.2, -2*pi/3]"))
    assert load().trajectory.initial_error[2] == pytest.approx(-2 * math.pi / 3)
    _, load = _load(tmp_path, BASE.replace("[0.15, 0.2, pi/6]", "[0.15, 0.2, half]"))
    with pytest.raises(
        ConfigError, match=r"trajectory\.initial_error\[2\]: not a number or a multiple of pi"
    ):
        load()


def test_unknown_controller_name(eight):
    with pytest.raises(ConfigError, match="no controller named 'pid'"):
        eight.for_controller("pid")


def test_schema_describes_the_models():
    schema = json_schema()
    text = json.dumps(schema)
    assert "controllers" in schema["properties"] and "lambda" in text and "afvsc" in text
