"""The JSON Schema of the machine language, for editors (yaml-language-server) and tools."""
from __future__ import annotations

import json
from importlib import resources


def machine_schema() -> dict:
    return json.loads(resources.files(__package__).joinpath("machine.schema.json").read_text("utf-8"))
__all__ = ["machine_schema"]
