# pre-commit install   (then every commit runs these; `pre-commit run --all-files` by hand)
# The hooks use the tools of the development install (.venv, `pip install -e '.[test,dev]'`).
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy afvsc_cli
        entry: .venv/bin/mypy afvsc_cli
        language: system
        types: [python]
        pass_filenames: false
      - id: fast-tests
        name: pytest -m "not slow"
        entry: .venv/bin/python -m pytest -q -x -m "not slow" -p no:cacheprovider tests/config tests/control tests/test_layout.py
        language: system
        types: [python]
        pass_filenames: false
