"""``qweb demo``: the README's main job on bundled defaults.

Trains QWeb on a bundled task, evaluates the checkpoint greedily on held-out seeds,
and records one episode (screenshots, trace, HTML report). CLI code: it prints.
"""

from __future__ import annotations

import argparse
import json

from trainers.cli import train
from trainers.cli.arg_types import env_steps, positive_int, run_seed
from trainers.cli.common import OneLineParser
from trainers.run.seeding import TEST_SEED_BASE as EVAL_SEED  # the test block: no training or validation episode

HELP = "the quick-start main job: train, evaluate, record"
"""The line ``qweb --help`` shows for this command."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``qweb demo``."""
    p.add_argument("--task", default="enter-password")
    p.add_argument("--steps", type=env_steps, default=4000, help="training env steps (default: 4000)")
    p.add_argument("--out", default="runs/demo",
                   help="demo folder: train/ (the run), eval.json, record/; a demo folder there is continued")
    p.add_argument("--episodes", type=positive_int, default=100, help="held-out evaluation episodes (default: 100)")
    p.add_argument("--seed", type=run_seed, default=0, help="the training run's seed (default: 0)")
    p.add_argument("train_args", nargs=argparse.REMAINDER, help="more `qweb train` options after --")


def run(args: argparse.Namespace) -> int:
    """Train, evaluate and record; returns the exit status."""
    from browser_env import make_env
    from browser_env.tasks import get_task
    from trainers.evaluation.policy import make_checkpoint_policy
    from trainers.evaluation.record import record
    from trainers.evaluation.rollout import run_episodes
    from trainers.run.checkpoint import load_checkpoint
    from trainers.run.out_folder import claim_out_folder

    get_task(args.task)
    extra = list(args.train_args or [])
    if extra[:1] == ["--"]:
        extra = extra[1:]
    # A demo folder is the demo's own: running the demo again continues its run and replaces its
    # recording; a folder that is no demo is refused (trainers.run.out_folder).
    with claim_out_folder(args.out, "demo", resume=True) as out:
        train_dir = out / "train"
        train_argv = ["--task", args.task, "--steps", str(args.steps), "--out", str(train_dir),
                      "--seed", str(args.seed)]
        # Continue the run, or start it again where an earlier demo stopped before its first checkpoint.
        ckpt = train_dir / "checkpoint.pt"
        train_argv.append("--resume" if ckpt.exists() else "--overwrite")
        if not ckpt.exists() or load_checkpoint(ckpt).counters["global_step"] < args.steps:
            parser = OneLineParser(prog="qweb demo: train")
            train.add_arguments(parser)
            train.run(parser.parse_args(train_argv + extra))
        policy = make_checkpoint_policy(train_dir / "checkpoint.pt")
        with claim_out_folder(out / "record", "record", overwrite=True) as record_dir:
            env = make_env(args.task)
            try:
                result = run_episodes(env, policy, args.episodes, EVAL_SEED)
                result["policy"] = str(train_dir / "checkpoint.pt")
                (out / "eval.json").write_text(json.dumps(result, indent=1))
                record(env, policy, 1, record_dir, seed=EVAL_SEED)
            finally:
                env.close()
    print(
        f"{args.task}: greedy success {result['success_rate']:.3f} over {result['episodes']} held-out episodes "
        f"(seeds {EVAL_SEED}..); eval {out / 'eval.json'}, curve {train_dir / 'learning_curve.png'}, "
        f"episode report {out / 'record' / 'index.html'}"
    )
    return 0
