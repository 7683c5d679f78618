"""Greedy evaluation on several pages at once: one forward pass acts for every page, one round trip steps them.

``run_episodes_batched`` gives what ``trainers.evaluation.rollout.run_episodes`` gives for the same
policy and seeds: episode i runs on seed ``seed + i`` with a fresh no-op memory, whichever page
runs it, and the rows come back in seed order. A greedy policy's episode depends only on its seed
and the network, so the pages may take the episodes in any order; the one difference is float
rounding, a batched forward pass against a batch of one (an argmax tie within rounding could
fall the other way; ``tests/trainers/test_batched_eval.py`` compares the two).

The pages are the per-env view of ``trainers.dqn.collect`` (``reset(which, seeds, options)``,
``step(actions)``); a page left without an episode is stepped idle and its results are ignored.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from agent import NoopMemory
from trainers.evaluation.policy import GreedyPolicy
from trainers.evaluation.rollout import episode_row, missing_items, run_episodes, summary

IDLE_ACTION = {"element": 0, "kind": 0, "field": 0}
"""What a page without an episode is given; its step results are ignored."""


class _Running:
    """One page's episode in progress."""

    def __init__(self, seed: int, obs: dict, info: dict, memory: NoopMemory | None) -> None:
        self.seed, self.obs, self.info = seed, obs, info
        self.fields = {f["key"]: f["value"] for f in obs["fields"]}
        self.total, self.steps = 0.0, 0
        self.start = self.reached = float(info.get("potential", 0.0))
        self.missing = missing_items(info)
        self.memory = memory
        if memory is not None:
            memory.reset()


def run_episodes_batched(envs: Any, policy: GreedyPolicy, episodes: int, seed: int, task: str,
                         on_episode: Callable[[dict], None] | None = None, reset_options: dict | None = None) -> dict:
    """Run ``episodes`` greedy episodes (episode i on seed ``seed + i``) over the pages of ``envs``.

    Args:
        envs: the pages (``trainers.dqn.collect.VectorEnvs``), between episodes;
            every page is reset by this call (a page beyond the last episode runs none).
        policy: the greedy policy (its network, vocabulary, greedy mode and no-op setting).
        episodes: how many.
        seed: the first episode's seed.
        task: the task's name, for the result.
        on_episode: called with each episode's row as it ends (in the order they end).
        reset_options: ``reset`` options for every episode, as ``run_episodes`` takes them.

    Returns:
        ``run_episodes``' dict, its ``per_episode`` rows in seed order.
    """
    n = envs.num_envs
    loops = None if policy.noops is None else policy.noops.loops
    memories = [None if loops is None else NoopMemory(loops=loops) for _ in range(n)]
    pages: list[_Running | None] = [None] * n
    rows: list[dict] = []
    # Every page is reset at first (a vector env's first reset must start them all).
    options = dict(reset_options) if reset_options else None
    for i, (obs, info) in enumerate(envs.reset(list(range(n)), [seed + i for i in range(n)], options)):
        pages[i] = _Running(seed + i, obs, info, memories[i]) if i < episodes else None
    next_episode = min(n, episodes)
    while any(p is not None for p in pages):
        running = [p for p in pages if p is not None]
        chosen = iter(policy.decide_batch([p.obs for p in running], [p.memory for p in running])[0])
        actions = [next(chosen) if p is not None else IDLE_ACTION for p in pages]
        ended = []
        for i, (p, (obs, reward, terminated, truncated, info)) in enumerate(zip(pages, envs.step(actions), strict=True)):
            if p is None:
                continue
            p.total += reward
            p.steps += 1
            p.reached = max(p.reached, float(info.get("potential", 0.0)))
            p.obs, p.info = obs, info
            if terminated or truncated:
                rows.append(episode_row(p.seed, p.fields, info, p.total, p.steps, truncated, p.start, p.reached))
                if reset_options:
                    rows[-1]["missing_start"] = p.missing
                if on_episode is not None:
                    on_episode(rows[-1])
                pages[i] = None
                ended.append(i)
        which = ended[: max(0, episodes - next_episode)]
        if which:
            seeds = [seed + next_episode + k for k in range(len(which))]
            for i, s, (obs, info) in zip(which, seeds, envs.reset(which, seeds, options), strict=True):
                pages[i] = _Running(s, obs, info, memories[i])
            next_episode += len(which)
    rows.sort(key=lambda r: r["seed"])
    return summary(task, policy.name, rows)


def evaluate_on(envs: Any, policy: GreedyPolicy, episodes: int, seed: int, task: str) -> dict:
    """The trainer's evaluation: batched on ``envs``' evaluation pages when it has several, else on its one env."""
    if envs.num_envs > 1:
        return run_episodes_batched(envs.eval_pages(), policy, episodes, seed, task)
    return run_episodes(envs.eval_env(), policy, episodes, seed)
