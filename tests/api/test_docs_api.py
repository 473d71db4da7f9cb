"""docs/api.md's code blocks run, and print what the page says they print."""

from __future__ import annotations

import contextlib
import io
import re
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "api.md"
BLOCK = re.compile(r"^```(\w+)\n(.*?)^```$", re.S | re.M)


def blocks() -> list[tuple[str, str]]:
    """(language, code) of every fenced block of the page, in order."""
    return [(m.group(1), m.group(2)) for m in BLOCK.finditer(PAGE.read_text())]


def test_the_page_has_the_worked_example():
    python = [code for lang, code in blocks() if lang == "python"]
    assert len(python) >= 2
    text = "\n".join(python)
    for step in ("load_experiment(", "with_overrides(", "simulate(", "tracking_figure("):
        assert step in text


def test_the_code_blocks_run_and_print_what_the_page_shows(tmp_path, monkeypatch):
    (tmp_path / "configs").mkdir()
    shutil.copy(ROOT / "configs" / "eight.yaml", tmp_path / "configs" / "eight.yaml")
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": "docs_api"}
    found = blocks()
    checked = 0
    for i, (lang, code) in enumerate(found):
        if lang != "python":
            continue
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code, f"{PAGE}:block{i}", "exec"), namespace)
        following = found[i + 1] if i + 1 < len(found) else None
        if following is not None and following[0] == "text":
            assert out.getvalue() == following[1], f"block {i} printed other text"
            checked += 1
        else:
            assert out.getvalue() == "", f"block {i} prints but the page shows no output"
    assert checked >= 1
    png = tmp_path / "fig06-and-xy_e.png"
    assert png.stat().st_size > 50_000
    fig = namespace["fig"]
    assert len(fig.axes) == 5  # Fig 6's four axes and one's own  # type: ignore[attr-defined]
