"""``qweb``: the command line. ``main`` parses and dispatches; each command is its own module here.

Every command module has ``HELP`` (its line in ``qweb --help``), ``add_arguments(parser)`` and
``run(args) -> int`` (the exit status). A refusal of bad input is one line, ``qweb: error: ...``,
with exit status 2.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from types import ModuleType

from trainers.cli import (
    bench,
    config,
    demo,
    eval_inet,
    export,
    fill,
    presets,
    pretrained,
    record,
    show,
    tasks,
    train,
    train_inet,
)
from trainers.cli import eval as eval_cmd
from trainers.cli.common import OneLineParser

COMMANDS: dict[str, ModuleType] = {
    "tasks": tasks, "presets": presets, "config": config, "train": train, "eval": eval_cmd, "record": record,
    "fill": fill, "show": show,
    "pretrained": pretrained, "export": export, "demo": demo, "bench": bench, "train-inet": train_inet, "eval-inet": eval_inet,
}
"""Each ``qweb`` command and the module that implements it."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every command."""
    ap = OneLineParser(prog="qweb", description="Train and evaluate QWeb agents on real web pages.")
    ap.add_argument("-v", "--verbose", action="store_true", help="log at INFO level")
    sub = ap.add_subparsers(dest="command", required=True)
    for name, module in COMMANDS.items():
        p = sub.add_parser(name, help=module.HELP)
        module.add_arguments(p)
        p.set_defaults(func=module.run)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``qweb`` console script."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    from browser_env.browser import BrowserNotFoundError
    from browser_env.session import PageScriptError
    from browser_env.tasks import UnknownTaskError

    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # `qweb presets | head`: the reader has what it wanted
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - Python flushes stdout at exit; give it somewhere to go
        return 0
    except (UnknownTaskError, PageScriptError, BrowserNotFoundError, ValueError, OSError) as exc:
        print(f"qweb: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("qweb: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
