"""``qweb train``: train a run from a preset (or a task), or continue one from its checkpoint.

``qweb train`` takes a preset (or a task) and where to run it; every hyper-parameter is a key
of the preset's tables, changed with ``--set TABLE.KEY=VALUE`` (``trainers.run.spec``), and
``--resume`` reads the whole run back from its checkpoint. This module is CLI code: it prints
its summary.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
from pathlib import Path

from trainers.cli.arg_types import env_steps, int_in, run_seed
from trainers.distributed.config import RayConfig, ray_config_from
from trainers.run.checkpoint import load_checkpoint
from trainers.run.out_folder import OVERWRITE_HELP, claim_out_folder
from trainers.run.spec import TrainSpec, fresh_spec, resumed_spec

HELP = 'train a QWeb agent'
"""The line ``qweb --help`` shows for this command."""


def _fresh(args: argparse.Namespace) -> TrainSpec:
    return fresh_spec(preset=args.preset, task=args.task, steps=args.steps, seed=args.seed, sets=tuple(args.sets),
                      init_from=args.init_from, trainer=args.trainer, inet=args.inet)


def _spec(args: argparse.Namespace, out: Path) -> TrainSpec:
    """The run to train: from its checkpoint on --resume, else from the preset or task."""
    if not args.resume:
        return _fresh(args)
    given = {"preset": args.preset, "task": args.task, "seed": args.seed, "init_from": args.init_from,
             "trainer": args.trainer, "inet": args.inet}
    return resumed_spec(load_checkpoint(out / "checkpoint.pt"), steps=args.steps, given=given, sets=tuple(args.sets))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``qweb train``: what to run and where; every hyper-parameter is a preset key (``--set``)."""
    add = parser.add_argument
    add("--preset", default=None, metavar="NAME", help="a named preset (`qweb presets`; `qweb config show NAME`)")
    add("--task", default=None, help="train on this task with the default config (no preset)")
    add("--steps", type=env_steps, default=None,
        help="env steps to train to (default: the preset's; 10000 without one; on --resume, the run's own)")
    add("--out", required=True, help="run folder (metrics.jsonl, checkpoint.pt, best.pt, learning_curve.png, tb/)")
    add("--seed", type=run_seed, default=None, help="training seed: episodes, init, exploration (default: 0)")
    add("--set", dest="sets", action="append", default=[], metavar="TABLE.KEY=VALUE",
        help="override one preset key, e.g. dqn.batch_size=64 or model.shallow=true (repeatable; keys: "
        "`qweb config show NAME`)")
    add("--resume", action="store_true",
        help="continue the run in --out from its checkpoint.pt, with the config saved there (only --steps may grow)")
    add("--overwrite", action="store_true", help=OVERWRITE_HELP)
    add("--init-from", default=None, metavar="CKPT",
        help="start from CKPT's vocabulary and weights (fresh counters, replay, optimizer); parts the config adds "
        "start at zero weight")
    add("--trainer", choices=["dqn", "meta"], default=None,
        help="dqn (default), or meta: MetaQWeb on tasks made by RRND and a frozen --inet")
    add("--inet", default=None, metavar="CKPT", help="--trainer meta: the INET checkpoint (qweb train-inet)")
    add("--no-progress", action="store_true", help="hide the progress bar")
    add("--ray", action="store_true", help="collect with Ray actors (trainers.distributed; pip install 'qweb[ray]')")
    add("--ray-address", default=None, metavar="auto|HOST:PORT",
        help="--ray: the cluster to join (default: start a local Ray instance)")
    add("--num-actors", type=int_in(ge=1, le=256), default=2, metavar="N",
        help="--ray: rollout actors, one browser each (default: 2)")
    add("--envs-per-actor", type=int_in(ge=1, le=64), default=1, metavar="M",
        help="--ray: pages per actor's browser (default: 1)")


def run(args: argparse.Namespace) -> int:
    """Train; print the final evaluation. Returns the exit status."""
    from browser_env.tasks import get_task

    if not args.resume:  # a bad preset, task or value is refused before the folder is touched
        spec = _fresh(args)
        task = get_task(spec.task)
        if spec.configs["reward"].augment and not task.potential:
            raise ValueError(f"reward.augment: the {spec.task} page reports no potential (it has no goal items), so "
                             "the augmented reward would be 0 (docs/usage.md, official pages)")
        if spec.init_from and not spec.init_preset() and not os.path.exists(spec.init_from):
            raise ValueError(f"--init-from: no checkpoint at {spec.init_from}")
        if spec.trainer == "meta" and (not spec.inet or not os.path.exists(spec.inet)):
            raise ValueError("--trainer meta needs --inet CKPT, an existing INET checkpoint (qweb train-inet)")
    ray_config = ray_config_from(args, None if args.resume else spec)
    # The folder is checked, marked and locked for the whole run (trainers.run.out_folder).
    with claim_out_folder(args.out, "train", resume=args.resume, overwrite=args.overwrite) as out:
        spec = _spec(args, out)
        return _train_in(spec, out, resume=args.resume, progress=not args.no_progress and sys.stderr.isatty(),
                         ray_config=ray_config)


def _init_checkpoint(spec: TrainSpec, out: Path, progress: bool) -> str | None:
    """The checkpoint the run starts from: ``init_from``, or the final checkpoint of its ``preset:NAME`` run.

    That run trains first, in ``OUT/init/NAME`` (continued there when an earlier try stopped), with the same seed.
    """
    name = spec.init_preset()
    if name is None:
        return spec.init_from
    stage_out = out / "init" / name.replace("/", "__")
    stage_ckpt = stage_out / "checkpoint.pt"
    if stage_ckpt.exists():
        ckpt = load_checkpoint(stage_ckpt)
        done = ckpt.finished
        stage = None if done else resumed_spec(ckpt)  # a finished stage is only read, never resumed
    else:
        stage, done = fresh_spec(preset=name, seed=spec.configs["dqn"].seed), False
    if not done:
        with claim_out_folder(stage_out, "train", resume=stage_ckpt.exists()) as folder:
            _train_in(stage, folder, resume=stage_ckpt.exists(), progress=progress)
    return str(stage_ckpt)


def _train_in(spec: TrainSpec, out: Path, resume: bool, progress: bool, ray_config: RayConfig | None = None) -> int:
    """Train ``spec`` in its claimed run folder; print and write the summary."""
    from trainers.dqn.trainer import Trainer

    init_from = _init_checkpoint(spec, out, progress) if not resume else None
    trainer_cls, extra = Trainer, ()
    if spec.trainer == "meta":
        from trainers.meta.trainer import MetaTrainer

        trainer_cls, extra = MetaTrainer, (spec.inet,)
    if ray_config is not None:  # --ray: the env steps come from Ray actors (trainers.distributed)
        from trainers.distributed.trainer import RayTrainer

        trainer_cls, extra = functools.partial(RayTrainer, ray_config=ray_config), ()
    c = spec.configs
    trainer = trainer_cls(
        spec.task, *extra, c["model"], c["dqn"], c["reward"], c["curriculum"],
        total_steps=spec.steps, out_dir=out, resume=resume, progress=progress,
        env_kwargs=spec.env_kwargs(), init_from=init_from, run_info=spec.run_info(),
    )
    result = trainer.run()
    if result.stopped_early is not None and not result.eval:
        print(f"{spec.task}: the run in {out} stopped early at step {result.stopped_early} (dqn.stop_success); "
              "nothing to do")
        return 0
    summary = {
        "task": spec.task,
        "preset": spec.preset,
        "global_step": result.global_step,
        "episodes": result.episodes,
        "stopped_early": result.stopped_early,
        "eval": result.eval,
        "time": {k: round(v, 2) for k, v in result.timers.items()},
        "out": result.out_dir,
        "best_score": list(trainer.best_score) if trainer.best_score is not None else None,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    ev = result.eval
    print(
        f"{spec.task}: {result.global_step} steps"
        f"{' (stopped early: dqn.stop_success held)' if result.stopped_early is not None else ''}, "
        f"{result.episodes} episodes; greedy eval on "
        f"{ev.get('episodes', 0)} validation seeds: success {ev.get('success_rate', float('nan')):.3f}, "
        f"mean reward {ev.get('mean_reward', float('nan')):.3f}"
    )
    if "meta" in ev:
        print(f"on INET-generated tasks: success {ev['meta']['success_rate']:.3f}, mean reward {ev['meta']['mean_reward']:.3f}")
    print(f"checkpoint: {out / 'checkpoint.pt'}  curve: {out / 'learning_curve.png'}")
    if trainer.best_score is not None:
        print(f"best evaluation so far (success {trainer.best_score[0]:.3f}): {out / 'best.pt'}")
    return 0
