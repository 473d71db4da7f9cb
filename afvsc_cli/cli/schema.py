"""`afvsc schema`: the JSON Schema of experiment files, for editors."""

from __future__ import annotations

import json

from ..config import json_schema


def schema_command() -> None:
    """Print the JSON Schema of experiment YAML files."""
    print(json.dumps(json_schema(), indent=2))
