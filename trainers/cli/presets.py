"""``qweb presets``: the named presets, with the result each reproduces."""

from __future__ import annotations

import argparse
import json

from trainers.presets import list_presets, load_preset

HELP = 'list the presets (one per results row)'
"""The line ``qweb --help`` shows for this command."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``qweb presets``."""
    p.add_argument("--json", action="store_true", help="print JSON")


def run(args: argparse.Namespace) -> int:
    """List the presets with the result each reproduces."""
    rows = [load_preset(name) for name in list_presets()]
    if args.json:
        print(json.dumps([{"name": p.name, "version": p.version, "task": p.task, "steps": p.run["steps"],
                           "description": p.description, "reproduces": p.reproduces} for p in rows], indent=1))
        return 0
    w = max(len(p.name) for p in rows) + 1
    print(f"{'preset':{w}} {'steps':>7}  what it trains; the result it reproduces")
    for p in rows:
        print(f"{p.name:{w}} {p.run['steps']:>7}  {p.description}")
        if p.reproduces:
            print(f"{'':{w}} {'':>7}    {p.reproduces}")
    return 0
