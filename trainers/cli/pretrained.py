"""``qweb pretrained``: the policies that ship with qweb (``--policy pretrained:NAME``)."""

from __future__ import annotations

import argparse
import json

from trainers.pretrained import FOLDER, index

HELP = "list the shipped policies (--policy pretrained:NAME)"
"""The line ``qweb --help`` shows for this command."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``qweb pretrained``."""
    p.add_argument("--json", action="store_true", help="print JSON")


def run(args: argparse.Namespace) -> int:
    """List every shipped policy: name, task, preset and seed, test result, size."""
    rows = index()
    for row in rows.values():
        path = FOLDER / row["file"]
        row["bytes"] = path.stat().st_size if path.is_file() else None
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    if not rows:
        print("no policy ships with this install")
        return 0
    w = max(len(n) for n in rows) + len("pretrained:") + 1
    print(f"{'policy':{w}} {'size':>8}  task; preset and seed that reproduce it; test result")
    for name, row in rows.items():
        size = f"{row['bytes'] / 1e6:.2f} MB" if row["bytes"] is not None else "missing"
        print(f"{'pretrained:' + name:{w}} {size:>8}  {row['task']}; {row['preset']} seed {row['seed']}; {row['test']}")
    return 0
