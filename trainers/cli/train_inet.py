"""``qweb train-inet``: train the INET instructor (MetaQWeb, section 5.1).

``qweb train-inet --task T --steps N --out DIR [--pool K] [--set dqn.batch_size=64]`` collects K
(goal, instruction) pairs in the browser once, then trains INET offline. Hyper-parameters are keys
of two tables, as in ``qweb train``: ``model`` (``agent.inet.INETConfig``) and ``dqn``
(``trainers.run.config.DQNConfig``), each changed with ``--set TABLE.KEY=VALUE``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from typing import Any

from agent.inet import INETConfig
from trainers.cli.arg_types import element_cap, env_steps, int_in, run_seed
from trainers.presets import parse_override
from trainers.run.config import DQNConfig
from trainers.run.out_folder import OVERWRITE_HELP, claim_out_folder

TABLES: dict[str, type] = {"model": INETConfig, "dqn": DQNConfig}
"""The config tables ``--set`` reaches, and the dataclass of each."""
DQN_DEFAULTS = {"eval_interval": 500, "checkpoint_interval": 1000}
"""INET's own defaults where DQNConfig's suit the page trainer (its episodes are one step)."""

HELP = "train the INET instructor (MetaQWeb, section 5.1)"
"""The line ``qweb --help`` shows for this command."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``qweb train-inet``."""
    parser.add_argument("--task", required=True, help="task whose episodes give the (goal, instruction) pairs")
    parser.add_argument("--steps", type=env_steps, default=3000, help="one-step instruction episodes to train (default: 3000)")
    parser.add_argument("--out", required=True, help="run folder (pool.json, metrics.jsonl, checkpoint.pt, learning_curve.png)")
    parser.add_argument("--pool", type=int_in(ge=1, le=100_000), default=300, help="goals collected for training (default: 300)")
    parser.add_argument("--eval-pool", type=int_in(ge=1, le=100_000), default=100,
                        help="held-out goals evaluated during training (default: 100)")
    parser.add_argument("--resume", action="store_true", help="continue the run in --out from its checkpoint.pt")
    parser.add_argument("--overwrite", action="store_true", help=OVERWRITE_HELP)
    parser.add_argument("--element-cap", type=element_cap, default=100, help="most DOM elements observed (default: 100)")
    parser.add_argument("--seed", type=run_seed, default=0, help="training seed: goals, init, exploration (default: 0)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="TABLE.KEY=VALUE",
                        help="change one key of model (INETConfig) or dqn (DQNConfig), e.g. dqn.batch_size=64 "
                        "(repeatable)")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def inet_configs(sets: list[str] | tuple[str, ...], seed: int = 0) -> tuple[INETConfig, DQNConfig]:
    """INET's and the learner's configs: the defaults (``DQN_DEFAULTS`` on top) with the ``--set`` items.

    Raises:
        ValueError: naming the item, for a table or key that does not exist or a value out of range.
    """
    values: dict[str, dict[str, Any]] = {"model": {}, "dqn": {**DQN_DEFAULTS, "seed": seed}}
    for text in sets:
        table, key, value = parse_override(text)
        if table not in TABLES:
            raise ValueError(f"--set {text}: train-inet has the tables {', '.join(TABLES)}, not {table!r}")
        if key not in {f.name for f in dataclasses.fields(TABLES[table])}:
            raise ValueError(f"--set {text}: {TABLES[table].__name__} has no field {key!r}")
        values[table][key] = value
    try:
        config, dqn = INETConfig(**values["model"]), DQNConfig(**values["dqn"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--set: {exc}") from exc
    try:
        config.encoder_config()  # INETConfig's sizes are checked by the QWebConfig it builds
    except ValueError as exc:
        raise ValueError(f"INET config: {str(exc).replace('field_tokens', 'key_tokens')}") from exc
    return config, dqn


def run(args: argparse.Namespace) -> int:
    """Train INET; print the held-out accuracy. Returns the exit status."""
    from browser_env.tasks import get_task
    from trainers.meta.inet_trainer import INETTrainer

    get_task(args.task)  # an unknown task is refused before the folder is touched
    config, dqn = inet_configs(args.sets, args.seed)
    with claim_out_folder(args.out, "train-inet", resume=args.resume, overwrite=args.overwrite) as out:
        trainer = INETTrainer(
            args.task, config, dqn, total_steps=args.steps, out_dir=out, pool=args.pool, eval_pool=args.eval_pool,
            resume=args.resume, progress=not args.no_progress and sys.stderr.isatty(), element_cap=args.element_cap,
        )
        ev = trainer.run()
        (out / "summary.json").write_text(json.dumps({"task": args.task, "global_step": trainer.global_step,
                                                      "pool": len(trainer.pool), "eval": ev}, indent=1))
    print(f"{args.task}: INET trained {trainer.global_step} steps on {len(trainer.pool)} goals; held-out "
          f"{ev['instructions']} instructions: {ev['fully_right_rate']:.3f} fully right, field accuracy "
          f"{ev['field_accuracy']:.3f}")
    print(f"checkpoint: {out / 'checkpoint.pt'}  curve: {out / 'learning_curve.png'}")
    return 0
