"""``qweb show``: a screenshot of one episode's page, optionally after the oracle's first steps."""

from __future__ import annotations

import argparse
from pathlib import Path

from trainers.cli.arg_types import episode_seed, nonneg_int
from trainers.cli.common import add_task_arguments, make_env

HELP = "screenshot one episode's page"
"""The line ``qweb --help`` shows for this command."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``qweb show``."""
    add_task_arguments(p)
    p.add_argument("--seed", type=episode_seed, default=0, help="the episode's seed (default: 0)")
    p.add_argument("--screenshot", required=True, help="PNG file to write")
    p.add_argument("--oracle-steps", type=nonneg_int, default=0, help="let the oracle act this many steps first")




def run(args: argparse.Namespace) -> int:
    """Save a screenshot of one episode's first page (or after the oracle's steps)."""
    env = make_env(args.task, args.form, args.spec)
    try:
        obs, info = env.reset(seed=args.seed)
        for _ in range(args.oracle_steps):
            action = env.unwrapped.oracle_action()
            if action is None:
                break
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        out = Path(args.screenshot)
        out.parent.mkdir(parents=True, exist_ok=True)
        env.unwrapped.page.screenshot(path=str(out))
    finally:
        env.close()
    print(f"{env.unwrapped.task.name} seed {args.seed}: {obs['utterance']}")
    print("fields: " + ", ".join(f"{f['key']}={f['value']!r}" for f in obs["fields"]))
    print(f"screenshot: {out}")
    return 0
