"""What ``qweb train`` and ``qweb record`` call (the parser itself lives in ``trainers.cli``).

The options are generated from the config dataclasses (``trainers.config``), so every
hyper-parameter has a flag with its docstring as help. This module is CLI code: it
prints its summary.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from agent import QWebConfig
from trainers.cli_types import element_cap, env_steps, episode_seed, int_in
from trainers.config import CurriculumConfig, DQNConfig, RewardConfig, add_config_arguments, config_from_args
from trainers.evaluate import GreedyPolicy, make_checkpoint_policy
from trainers.out_folder import OVERWRITE_HELP, check_writable, claim_out_folder

__all__ = [
    "add_record_arguments",
    "add_train_arguments",
    "build_configs",
    "check_writable",
    "make_checkpoint_policy",
    "run_record",
    "run_train",
]


def _has_option(parser: argparse.ArgumentParser, flag: str) -> bool:
    # The lead's parser may already define --task/--seed; argparse has no public lookup.
    return flag in parser._option_string_actions


def _add(parser: argparse.ArgumentParser, flag: str, **kwargs: object) -> None:
    if not _has_option(parser, flag):
        parser.add_argument(flag, **kwargs)


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``qweb train`` (those already on ``parser`` are left alone)."""
    _add(parser, "--task", required=True, help="task name, e.g. enter-text")
    _add(parser, "--steps", type=env_steps, default=10_000, help="env steps to train in total (default: 10000)")
    _add(parser, "--out", required=True, help="run folder (metrics.jsonl, checkpoint.pt, learning_curve.png)")
    _add(parser, "--resume", action="store_true", help="continue the run in --out from its checkpoint.pt")
    _add(parser, "--overwrite", action="store_true", help=OVERWRITE_HELP)
    _add(parser, "--init-from", default=None, metavar="CKPT",
         help="start a new run from CKPT's vocabulary and weights (counters, replay and optimizer fresh); the "
              "config may add inputs or parts (such as --shallow-context), which start at zero weight; "
              "with --resume it must name the run's own CKPT")
    _add(parser, "--element-cap", type=element_cap, default=100, help="most DOM elements observed (default: 100)")
    _add(parser, "--no-progress", action="store_true", help="hide the progress bar")
    _add(parser, "--trainer", choices=["dqn", "meta"], default="dqn",
         help="dqn: the task's own instructions and rewards; meta: MetaQWeb, tasks made by RRND and a frozen "
         "--inet (default: dqn)")
    _add(parser, "--inet", default=None, help="--trainer meta: the INET checkpoint (qweb train-inet)")
    groups = (
        ("model", QWebConfig, ""),
        ("dqn", DQNConfig, None),
        ("reward augmentation", RewardConfig, None),
        ("curriculum", CurriculumConfig, None),
    )
    for title, cls, prefix in groups:
        group = parser.add_argument_group(title)
        skip = tuple(name for name in ("seed",) if _has_option(parser, f"--{name}"))
        add_config_arguments(group, cls, prefix=prefix, skip=skip)


def build_configs(args: argparse.Namespace) -> tuple[QWebConfig, DQNConfig, RewardConfig, CurriculumConfig]:
    """The four configs from parsed ``qweb train`` arguments."""
    return (
        config_from_args(QWebConfig, args, prefix=""),
        config_from_args(DQNConfig, args),
        config_from_args(RewardConfig, args),
        config_from_args(CurriculumConfig, args),
    )


def run_train(args: argparse.Namespace) -> int:
    """Train; print the final evaluation. Returns the exit status."""
    from browser_env.tasks import get_task
    from trainers.dqn import Trainer

    get_task(args.task)  # an unknown task: UnknownTaskError, with the list of known ones
    model_cfg, dqn_cfg, reward_cfg, curriculum_cfg = build_configs(args)
    init_from = getattr(args, "init_from", None)
    if init_from and not args.resume and not os.path.exists(init_from):
        raise ValueError(f"--init-from: no checkpoint at {init_from}")
    trainer_cls, extra = Trainer, ()
    if getattr(args, "trainer", "dqn") == "meta":
        from trainers.meta import MetaTrainer

        if not args.inet or not os.path.exists(args.inet):
            raise ValueError("--trainer meta needs --inet CKPT, an existing INET checkpoint (qweb train-inet)")
        trainer_cls, extra = MetaTrainer, (args.inet,)
    # The folder is checked, marked and locked for the whole run (trainers.out_folder).
    with claim_out_folder(args.out, "train", resume=args.resume, overwrite=getattr(args, "overwrite", False)) as out:
        return _train_in(args, out, trainer_cls, extra, (model_cfg, dqn_cfg, reward_cfg, curriculum_cfg), init_from)


def _train_in(args: argparse.Namespace, out: Path, trainer_cls: type, extra: tuple, configs: tuple,
              init_from: str | None) -> int:
    """``run_train`` inside its claimed run folder."""
    model_cfg, dqn_cfg, reward_cfg, curriculum_cfg = configs
    trainer = trainer_cls(
        args.task,
        *extra,
        model_cfg,
        dqn_cfg,
        reward_cfg,
        curriculum_cfg,
        total_steps=args.steps,
        out_dir=out,
        resume=args.resume,
        progress=not getattr(args, "no_progress", False) and sys.stderr.isatty(),
        env_kwargs={"element_cap": getattr(args, "element_cap", 100)},
        init_from=init_from,
    )
    result = trainer.run()
    summary = {
        "task": args.task,
        "global_step": result.global_step,
        "episodes": result.episodes,
        "eval": result.eval,
        "time": {k: round(v, 2) for k, v in result.timers.items()},
        "out": result.out_dir,
        "best_score": list(trainer.best_score) if trainer.best_score is not None else None,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    ev = result.eval
    print(
        f"{args.task}: {result.global_step} steps, {result.episodes} episodes; greedy eval on "
        f"{ev.get('episodes', 0)} held-out seeds: success {ev.get('success_rate', float('nan')):.3f}, "
        f"mean reward {ev.get('mean_reward', float('nan')):.3f}"
    )
    if "meta" in ev:
        print(f"on INET-generated tasks: success {ev['meta']['success_rate']:.3f}, mean reward {ev['meta']['mean_reward']:.3f}")
    print(f"checkpoint: {out / 'checkpoint.pt'}  curve: {out / 'learning_curve.png'}")
    if trainer.best_score is not None:
        print(f"best evaluation so far (success {trainer.best_score[0]:.3f}): {out / 'best.pt'}")
    return 0


def add_record_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``qweb record``."""
    _add(parser, "--task", required=True, help="task name")
    _add(parser, "--policy", required=True, help="oracle, random, or a checkpoint path")
    _add(parser, "--avoid-loops", action="store_true",
         help="a checkpoint acts without repeating an action in a page state it has been in this episode")
    _add(parser, "--episodes", type=int_in(ge=1, le=1000), default=3, help="episodes to record (default: 3)")
    _add(parser, "--out", required=True, help="output folder (index.html and one episode_NNN folder per episode)")
    _add(parser, "--overwrite", action="store_true",
         help="replace the recording already in --out: the files qweb wrote there are deleted first, any other file "
         "is left alone")
    _add(parser, "--seed", type=episode_seed, default=0, help="episode i uses seed SEED+i (default: 0)")
    _add(parser, "--element-cap", type=element_cap, default=100, help="most DOM elements observed (default: 100)")


def _record_policy(spec: str, avoid_loops: bool = False) -> object:
    from trainers.cli import make_policy  # one parser of --policy for eval and record

    return make_policy(spec, avoid_loops=avoid_loops)


def run_record(args: argparse.Namespace) -> int:
    """Record episodes with screenshots, traces and HTML reports. Returns the exit status."""
    from browser_env import make_env
    from browser_env.tasks import get_task
    from trainers.record import record

    get_task(args.task)  # an unknown task is refused before the folder is touched
    policy = _record_policy(args.policy, getattr(args, "avoid_loops", False))
    with claim_out_folder(args.out, "record", overwrite=getattr(args, "overwrite", False)) as out:
        env = make_env(args.task, element_cap=getattr(args, "element_cap", 100))
        try:
            results = record(env, policy, args.episodes, out, seed=args.seed)
        finally:
            env.close()
    wins = sum(r["success"] for r in results)
    kind = "greedy checkpoint" if isinstance(policy, GreedyPolicy) else args.policy
    print(f"{args.task}: recorded {len(results)} episodes of {kind} ({wins} successes) in {args.out}")
    print(f"open {Path(args.out) / 'index.html'}")
    return 0
