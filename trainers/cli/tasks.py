"""``qweb tasks``: list the tasks, bundled and official."""

from __future__ import annotations

import argparse
import json

HELP = 'list the tasks'
"""The line ``qweb --help`` shows for this command."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``qweb tasks``."""
    p.add_argument("--json", action="store_true", help="print JSON")


def run(args: argparse.Namespace) -> int:
    """List the tasks."""
    from browser_env.tasks import all_tasks

    tasks = [t.to_dict() for t in all_tasks().values()]
    if args.json:
        print(json.dumps(tasks, indent=2))
        return 0
    w = max(len(t["name"]) for t in tasks) + 1
    print(f"{'task':{w}} {'steps':>5} {'fields':>6} {'instructions':>14}  success")
    for t in tasks:
        space = "?" if t["instruction_space"] is None else f"{t['instruction_space']:,}"
        print(f"{t['name']:{w}} {t['max_steps']:>5} {t['max_fields']:>6} {space:>14}  {t['success']}")
    return 0
