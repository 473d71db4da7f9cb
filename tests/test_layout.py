"""The package's layers: every import inside afvsc_cli runs downward, never back up."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "afvsc_cli"

# lower number = lower layer; a module may import its own layer's folder or any lower one
LAYERS = {
    "": 0,  # errors, ops, paper, config_types, version, __init__
    "control": 1,  # each law with its own configuration section, the registry
    "config": 2,  # the experiment file: its sections, the laws' sections from the registry
    "model": 3,
    "sim": 4,
    "studies": 5,
    "robot": 5,
    "report": 6,
    "cli": 7,
    "api": 7,  # the Python API (afvsc_cli.api), beside the CLI: neither imports the other
}
# The package root re-exports the API, imported on first use (module __getattr__).
ROOT_REEXPORTS = ("afvsc_cli.api",)


def _folder(module: str) -> str:
    """The layer folder of a module or package name: 'sim' for afvsc_cli.sim.batch, '' for the top."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else ""


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> list[str]:
    """Absolute names of the afvsc_cli modules that `path` imports."""
    module = _module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("afvsc_cli"):
                out.append(target)
        elif isinstance(node, ast.Import):
            out += [a.name for a in node.names if a.name.startswith("afvsc_cli")]
    return out


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def test_every_import_runs_downward() -> None:
    upward = []
    for path in _modules():
        module = _module_name(path)
        if module == "afvsc_cli.__main__":
            continue  # the program's entry point sits above the CLI
        here = _folder(module)
        for target in _imports(path):
            there = _folder(target)
            if module == "afvsc_cli" and target in ROOT_REEXPORTS:
                continue
            if there != here and LAYERS[there] >= LAYERS[here]:
                upward.append(f"{module} ({here or 'top'}) imports {target} ({there or 'top'})")
    assert upward == []


def test_every_subpackage_says_what_lives_there() -> None:
    for init in PACKAGE.rglob("__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text()))
        assert doc, f"{init} has no docstring"


def test_the_layer_check_reads_relative_imports(tmp_path: Path) -> None:
    assert "afvsc_cli.model.plant" in _imports(PACKAGE / "model" / "firmware.py")
    assert _folder("afvsc_cli.sim") == "sim" and _folder("afvsc_cli.errors") == ""


def test_the_installed_version_is_the_package_s_own() -> None:
    """pyproject.toml reads the version from afvsc_cli/version.py: one home for it."""
    import tomllib
    from importlib.metadata import version

    from afvsc_cli.version import __version__

    project = tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert version("afvsc") == __version__
