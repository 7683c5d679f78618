"""What ``qweb train-inet`` and ``qweb eval-inet`` call (the parser itself lives in ``trainers.cli``).

``qweb train-inet --task T --steps N --out DIR [--pool K]`` collects K (goal, instruction)
pairs in the browser once, then trains INET offline; ``qweb eval-inet --policy CKPT --task T
--episodes N [--json]`` generates instructions for N held-out goals and reports the share
generated fully right, with the errors by field and cause. This module is CLI code: it prints.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agent.inet import INETConfig
from trainers.cli_types import element_cap, env_steps, episode_seed, int_in, positive_int
from trainers.config import DQNConfig, add_config_arguments, config_from_args
from trainers.out_folder import OVERWRITE_HELP, claim_out_folder

__all__ = ["add_eval_inet_arguments", "add_train_inet_arguments", "run_eval_inet", "run_train_inet"]


def _add(parser: argparse.ArgumentParser, flag: str, **kwargs: object) -> None:
    if flag not in parser._option_string_actions:  # the lead's parser may define some already
        parser.add_argument(flag, **kwargs)


def add_train_inet_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``qweb train-inet``."""
    _add(parser, "--task", required=True, help="task whose episodes give the (goal, instruction) pairs")
    _add(parser, "--steps", type=env_steps, default=3000, help="one-step instruction episodes to train (default: 3000)")
    _add(parser, "--out", required=True, help="run folder (pool.json, metrics.jsonl, checkpoint.pt, learning_curve.png)")
    _add(parser, "--pool", type=int_in(ge=1, le=100_000), default=300, help="goals collected for training (default: 300)")
    _add(parser, "--eval-pool", type=int_in(ge=1, le=100_000), default=100,
         help="held-out goals evaluated during training (default: 100)")
    _add(parser, "--resume", action="store_true", help="continue the run in --out from its checkpoint.pt")
    _add(parser, "--overwrite", action="store_true", help=OVERWRITE_HELP)
    _add(parser, "--element-cap", type=element_cap, default=100, help="most DOM elements observed (default: 100)")
    _add(parser, "--no-progress", action="store_true", help="hide the progress bar")
    add_config_arguments(parser.add_argument_group("INET"), INETConfig, prefix="")
    skip = tuple(n for n in ("seed",) if f"--{n}" in parser._option_string_actions)
    add_config_arguments(parser.add_argument_group("dqn"), DQNConfig, prefix="", skip=skip)
    parser.set_defaults(eval_interval=500, checkpoint_interval=1000)


def run_train_inet(args: argparse.Namespace) -> int:
    """Train INET; print the held-out accuracy. Returns the exit status."""
    from browser_env.tasks import get_task
    from trainers.inet_trainer import INETTrainer

    get_task(args.task)  # an unknown task is refused before the folder is touched
    config, dqn = config_from_args(INETConfig, args, prefix=""), config_from_args(DQNConfig, args)
    try:
        config.encoder_config()  # INETConfig's sizes are checked by the QWebConfig it builds
    except ValueError as exc:
        raise ValueError(f"INET config: {str(exc).replace('field_tokens', 'key_tokens')}") from exc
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


def add_eval_inet_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``qweb eval-inet``."""
    _add(parser, "--policy", required=True, help="an INET checkpoint (qweb train-inet's checkpoint.pt)")
    _add(parser, "--task", required=True, help="task whose held-out episodes give the goals")
    _add(parser, "--episodes", type=positive_int, default=200,
         help="held-out goals to write instructions for (default: 200)")
    _add(parser, "--seed", type=episode_seed, default=0, help="goal i comes from held-out episode SEED+i (default: 0)")
    _add(parser, "--element-cap", type=element_cap, default=100, help="most DOM elements observed (default: 100)")
    _add(parser, "--json", action="store_true", help="print one JSON object")


def evaluate_inet_checkpoint(policy: str, task: str, episodes: int, seed: int = 0, element_cap: int = 100) -> dict:
    """Collect ``episodes`` held-out goals of ``task`` and evaluate the INET checkpoint on them."""
    from trainers.inet_trainer import evaluate_instructions, load_inet
    from trainers.instruction_env import collect_pool
    from trainers.seeding import eval_seed

    if not Path(policy).exists():
        raise ValueError(f"--policy {policy!r} is not a file")
    loaded = load_inet(policy)
    samples = collect_pool(task, [eval_seed(seed + i) for i in range(episodes)], element_cap)
    result = evaluate_instructions(loaded.instructor, samples)
    return {"task": task, "policy": str(policy), "trained_on": loaded.task, **result}


def run_eval_inet(args: argparse.Namespace) -> int:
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
