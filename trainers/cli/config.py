"""``qweb config show PRESET``: a preset resolved, every key with its value."""

from __future__ import annotations

import argparse
import dataclasses
import json

from trainers.run.config import describe_field
from trainers.run.spec import fresh_spec

HELP = "show a preset's resolved config"
"""The line ``qweb --help`` shows for this command."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``qweb config``."""
    config_sub = p.add_subparsers(dest="config_command", required=True)
    show = config_sub.add_parser("show", help="print PRESET resolved, every key with its value")
    show.add_argument("preset", metavar="PRESET")
    show.add_argument("--set", dest="sets", action="append", default=[], metavar="TABLE.KEY=VALUE",
                      help="an override, as qweb train takes it")


def run(args: argparse.Namespace) -> int:
    """Print a preset resolved (``extends`` merged, ``--set`` applied), every key with its value and meaning."""
    spec = fresh_spec(preset=args.preset, sets=tuple(args.sets))
    print(f"# preset {args.preset}" + (f" with --set {' '.join(args.sets)}" if args.sets else ""))
    print("# every key can be changed with qweb train --set TABLE.KEY=VALUE")
    print(f"\n[run]\ntask = {json.dumps(spec.task)}\nsteps = {spec.steps}\ntrainer = {json.dumps(spec.trainer)}")
    print(f"element_cap = {spec.element_cap}")
    if spec.label_names is not None:
        print(f"label_names = {json.dumps(spec.label_names)}")
    if spec.init_from:
        print(f"init_from = {json.dumps(spec.init_from)}")
    for table, cfg in spec.configs.items():
        print(f"\n[{table}]")
        rows = [(f"{key} = {json.dumps(value)}", describe_field(type(cfg), key))
                for key, value in dataclasses.asdict(cfg).items()]
        width = max(len(line) for line, _ in rows)
        for line, doc in rows:
            print(f"{line:{width}}  # {doc}" if doc else line)
    return 0
