"""Policies that ship with qweb: ``qweb eval --policy pretrained:NAME``, listed by ``qweb pretrained``.

Each is a file of this folder made by ``qweb export`` from the ``best.pt`` of a preset's run
(chosen on the validation block), and ``index.json`` says, per name: the file, the preset and
training seed that reproduce it (``python benchmarks/run.py PRESET --seeds SEED``), the test result
of the exported file and the command that measured it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

FOLDER = Path(__file__).resolve().parent
INDEX = FOLDER / "index.json"
PREFIX = "pretrained:"


def index() -> dict[str, dict[str, Any]]:
    """Every shipped policy by name (``index.json``)."""
    return json.loads(INDEX.read_text())["policies"] if INDEX.exists() else {}


def resolve(spec: str) -> Path:
    """The file of ``pretrained:NAME``.

    Raises:
        ValueError: an unknown name (one line listing the shipped ones), or a listed file that is missing.
    """
    name = spec.removeprefix(PREFIX)
    known = index()
    if name not in known:
        raise ValueError(f"--policy {spec}: no shipped policy {name!r}; shipped: {', '.join(sorted(known)) or 'none'} "
                         "(qweb pretrained)")
    path = FOLDER / known[name]["file"]
    if not path.is_file():
        raise ValueError(f"--policy {spec}: {path} is missing from this install")
    return path
