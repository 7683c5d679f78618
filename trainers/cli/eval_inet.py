"""``qweb eval-inet``: the share of held-out goals whose instruction an INET checkpoint writes fully right.

With the errors by field and cause (wrong element, wrong attribute).
"""

from __future__ import annotations

import argparse
import json

from trainers.cli.arg_types import element_cap, episode_seed, positive_int
from trainers.meta.inet_trainer import evaluate_inet_checkpoint

HELP = 'evaluate an INET checkpoint on generated instructions'
"""The line ``qweb --help`` shows for this command."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``qweb eval-inet``."""
    parser.add_argument("--policy", required=True, help="an INET checkpoint (qweb train-inet's checkpoint.pt)")
    parser.add_argument("--task", required=True, help="task whose held-out episodes give the goals")
    parser.add_argument("--episodes", type=positive_int, default=200,
                        help="held-out goals to write instructions for (default: 200)")
    parser.add_argument("--seed", type=episode_seed, default=0, help="goal i comes from held-out episode SEED+i (default: 0)")
    parser.add_argument("--element-cap", type=element_cap, default=100, help="most DOM elements observed (default: 100)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    """Evaluate an INET checkpoint. Returns the exit status."""
    result = evaluate_inet_checkpoint(args.policy, args.task, args.episodes, args.seed, args.element_cap)
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"{result['task']}: INET {result['policy']}, {result['instructions']} instructions, "
          f"{result['fully_right_rate']:.3f} fully right, field accuracy {result['field_accuracy']:.3f}")
    for key, causes in sorted(result["errors"].items()):
        print(f"  {key}: " + ", ".join(f"{n} {cause}" for cause, n in causes.items()))
    return 0
