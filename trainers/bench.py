"""``qweb bench``: random-policy environment speed, resets included."""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

from trainers.rollout import RandomPolicy


def machine() -> str:
    """A one-line description of this machine."""
    return f"{os.cpu_count()} cores, {platform.machine()}, {platform.system()} (no GPU used)"


def bench_env(task: str, seconds: float, seed: int = 0, element_cap: int = 100) -> dict:
    """Step a random policy for ``seconds`` of wall-clock and count steps and episodes."""
    from browser_env import make_env

    env = make_env(task, element_cap=element_cap)
    policy = RandomPolicy()
    try:
        env.reset(seed=seed)  # the page load is not part of the measurement
        steps = episodes = 0
        start = time.perf_counter()
        while time.perf_counter() - start < seconds:
            policy.begin(seed + episodes)
            obs, info = env.reset(seed=seed + episodes)
            done = False
            while not done:
                obs, _, terminated, truncated, info = env.step(policy.act(env, obs, info))
                steps += 1
                done = terminated or truncated
            episodes += 1
        elapsed = time.perf_counter() - start
    finally:
        env.close()
    return {
        "task": task,
        "seconds": round(elapsed, 3),
        "steps": steps,
        "episodes": episodes,
        "steps_per_second": round(steps / elapsed, 1),
        "episodes_per_second": round(episodes / elapsed, 2),
        "machine": machine(),
    }


def bench_vector(task: str, seconds: float, num_envs: int, seed: int = 0) -> dict:
    """Like ``bench_env`` with ``num_envs`` pages stepped together (``WebVectorEnv``)."""
    from browser_env.vector import WebVectorEnv

    venv = WebVectorEnv(task, num_envs)
    policies = [RandomPolicy() for _ in range(num_envs)]
    try:
        obs, _ = venv.reset(seed=seed)
        for i, p in enumerate(policies):
            p.begin(seed + i)
        steps = episodes = 0
        start = time.perf_counter()
        while time.perf_counter() - start < seconds:
            acts = [p.act(None, o, None) for p, o in zip(policies, venv.unbatch(obs), strict=True)]
            # Sub-envs that autoreset this step take no action: count actions taken (resets included in time).
            steps += num_envs - int(venv.resetting().sum())
            obs, _, terminated, truncated, _ = venv.step(acts)
            episodes += int((terminated | truncated).sum())
        elapsed = time.perf_counter() - start
    finally:
        venv.close()
    return {
        "task": task, "num_envs": num_envs, "seconds": round(elapsed, 3), "steps": steps, "episodes": episodes,
        "steps_per_second": round(steps / elapsed, 1), "episodes_per_second": round(episodes / elapsed, 2),
        "machine": machine(),
    }


def add_bench_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``qweb bench``."""
    p.add_argument("--task", required=True)
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--num-envs", type=int, default=1, help="pages stepped together in one browser")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run_bench(args: argparse.Namespace) -> int:
    """Run the benchmark and print the result."""
    if args.num_envs > 1:
        r = bench_vector(args.task, args.seconds, args.num_envs, args.seed)
    else:
        r = bench_env(args.task, args.seconds, args.seed)
    if args.json:
        print(json.dumps(r))
    else:
        print(f"{r['task']}: {r['steps_per_second']} steps/s, {r['episodes_per_second']} episodes/s ({r['machine']})")
    return 0
