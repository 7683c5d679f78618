"""``qweb eval``: the greedy success of a policy (oracle, random or a checkpoint) on unseen episodes."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable

from tqdm import tqdm

from trainers.cli.arg_types import element_cap, episode_seed, num_envs, positive_int, probability
from trainers.cli.common import CAP_HELP, add_task_arguments, make_env, make_policy, page_kwargs_for
from trainers.evaluation.policy import GreedyPolicy
from trainers.evaluation.rollout import run_episodes
from trainers.run.seeding import TEST_SEED_BASE

HELP = 'evaluate a policy (oracle, random, pretrained:NAME or a checkpoint)'
"""The line ``qweb --help`` shows for this command."""


def _check_warm_start(env, seed: int) -> None:  # noqa: ANN001 - a QWebEnv
    """Refuse ``--warm-start-p`` for a task whose oracle has nothing to pre-solve (no goal items)."""
    _, info = env.reset(seed=seed)
    if not any(not g.get("terminal") for g in info.get("goal") or []):
        raise ValueError(f"--warm-start-p needs goal items for the oracle to pre-solve, and {env.unwrapped.task.name} "
                         "has none (official MiniWoB++ pages have no oracle)")


def success_by(rows: list[dict], key: Callable[[dict], str]) -> dict[str, dict]:
    """Episodes and success rate of the rows grouped by ``key(row)``, in key order."""
    groups: dict[str, list[bool]] = {}
    for r in rows:
        groups.setdefault(key(r), []).append(bool(r["success"]))
    return {k: {"episodes": len(v), "success_rate": sum(v) / len(v)} for k, v in sorted(groups.items())}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``qweb eval``."""
    add_task_arguments(p)
    p.add_argument("--policy", default="oracle", help="oracle, random, pretrained:NAME (qweb pretrained) or a checkpoint path")
    p.add_argument("--avoid-loops", action="store_true",
                   help="a checkpoint acts without repeating an action in a page state it has been in this episode "
                   "(on anyway when it was trained with --avoid-loops)")
    p.add_argument("--episodes", type=positive_int, default=100, help="episodes to run (default: 100)")
    p.add_argument("--seed", type=episode_seed, default=TEST_SEED_BASE,
                   help=f"episode i uses seed SEED+i (default: {TEST_SEED_BASE}, the test block, which no training "
                   "or validation episode uses)")
    p.add_argument("--element-cap", type=element_cap, default=None, help=CAP_HELP)
    p.add_argument("--warm-start-p", type=probability, default=0.0, metavar="P",
                   help="start each episode warm-started: the oracle pre-solves each goal item with probability P "
                   "(the warm-start curriculum); success is also given by the share held at reset")
    p.add_argument("--num-envs", type=num_envs, default=1, metavar="N",
                   help="a checkpoint's episodes run on N pages of one browser, one forward pass acting for all "
                   "(the same episodes as on one page, up to float rounding; default: 1)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _evaluate(env, policy, args: argparse.Namespace, tick: Callable[[dict], None]) -> dict:  # noqa: ANN001
    """``run_episodes`` on ``env``, or on ``--num-envs`` pages of the same task batched."""
    warm = {"warm_start_p": args.warm_start_p} if args.warm_start_p else None
    if args.num_envs == 1:
        return run_episodes(env, policy, args.episodes, args.seed, on_episode=tick, reset_options=warm)
    from browser_env.vector import WebVectorEnv
    from trainers.dqn.collect import VectorEnvs
    from trainers.evaluation.batched import run_episodes_batched

    task = env.unwrapped.task
    pages = VectorEnvs(WebVectorEnv(task, args.num_envs, **args.page_kwargs))
    try:
        return run_episodes_batched(pages, policy, args.episodes, args.seed, task.name, on_episode=tick,
                                    reset_options=warm)
    finally:
        pages.close()


def run(args: argparse.Namespace) -> int:
    """Evaluate a policy; with --json print one JSON object."""
    policy = make_policy(args.policy, avoid_loops=args.avoid_loops)
    if args.num_envs > 1 and not isinstance(policy, GreedyPolicy):
        raise ValueError(f"--num-envs {args.num_envs} takes a checkpoint policy; {args.policy} acts page by page "
                         "(leave --num-envs at 1)")
    args.page_kwargs = page_kwargs_for(policy, args.element_cap)  # the batched pages observe the same
    env = make_env(args.task, args.form, args.spec, **args.page_kwargs)
    try:
        if args.warm_start_p:
            _check_warm_start(env, args.seed)
        with tqdm(total=args.episodes, desc=f"eval {env.unwrapped.task.name}", unit="ep", disable=None, file=sys.stderr) as bar:
            seen = {"episodes": 0, "wins": 0}

            def tick(row: dict) -> None:
                seen["episodes"] += 1
                seen["wins"] += row["success"]
                bar.update(1)
                bar.set_postfix(success=f"{seen['wins'] / seen['episodes']:.2f}")

            result = _evaluate(env, policy, args, tick)
    finally:
        env.close()
    if args.policy not in ("oracle", "random"):
        result["policy"] = str(args.policy)
    result["element_cap"] = env.unwrapped.element_cap
    result["label_names"] = env.unwrapped.label_names
    if args.warm_start_p:
        result["warm_start_p"] = args.warm_start_p
        rows = result["per_episode"]
        result["success_by_start"] = success_by(rows, lambda r: f"{r['potential_start']:.3f}")
        result["success_by_missing"] = success_by(rows, lambda r: ",".join(r["missing_start"]) or "none")
    if args.json:
        print(json.dumps(result))
        return 0
    print(
        f"{result['task']}: policy {result['policy']}, {result['episodes']} episodes, "
        f"success {result['success_rate']:.3f}, mean reward {result['mean_reward']:.3f}, "
        f"mean steps {result['mean_steps']:.2f}"
    )
    for start, row in result.get("success_by_start", {}).items():
        print(f"  goal items held at reset {float(start):.0%}: {row['episodes']} episodes, success {row['success_rate']:.3f}")
    for missing, row in result.get("success_by_missing", {}).items():
        print(f"  missing at reset {missing}: {row['episodes']} episodes, success {row['success_rate']:.3f}")
    return 0
