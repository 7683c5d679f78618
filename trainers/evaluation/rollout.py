"""Running a policy for whole episodes: the oracle and random baselines, and evaluation.

A policy is anything with ``act(env, obs, info) -> action`` and an optional
``begin(seed)`` called before each episode.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

logger = logging.getLogger(__name__)


class Policy(Protocol):
    """What ``run_episodes`` drives."""

    name: str

    def act(self, env: Any, obs: dict, info: dict) -> dict:
        """The next action for the current observation."""
        ...


class OraclePolicy:
    """The task's own oracle (it reads the live page through the environment)."""

    name = "oracle"

    def act(self, env: Any, obs: dict, info: dict) -> dict:
        """The oracle's next action; a no-op invalid click if the oracle has nothing to do."""
        action = env.unwrapped.oracle_action()
        return action if action is not None else {"element": len(obs["elements"]), "kind": 0, "field": 0}


class RandomPolicy:
    """Uniform over the visible elements of the current tree, click or type, and fields."""

    name = "random"

    def __init__(self) -> None:
        """Create the policy; ``begin`` seeds it per episode."""
        self.rng = np.random.default_rng(0)

    def begin(self, seed: int) -> None:
        """Seed from the episode seed so runs are reproducible."""
        self.rng = np.random.default_rng([seed, 1])

    def act(self, env: Any, obs: dict, info: dict) -> dict:
        """A random action."""
        visible = [i for i, e in enumerate(obs["elements"]) if e["visible"]] or [0]
        n_fields = max(1, len(obs["fields"]))
        return {
            "element": int(self.rng.choice(visible)),
            "kind": int(self.rng.integers(2)),
            "field": int(self.rng.integers(n_fields)),
        }


def describe_action(action: dict, element: dict | None, fields: list[dict] | tuple[dict, ...]) -> str:
    """A step's action in words: ``click <a> 'aenean'``, ``type 'nh' into <input> 'password'``."""
    if element is None:
        return f"invalid: element index {action['element']}"
    target = f"<{element['tag']}> {str(element.get('text') or element.get('id') or '')[:30]!r}"
    if int(action["kind"]) == 1:
        value = fields[int(action["field"])]["value"] if int(action["field"]) < len(fields) else "?"
        return f"type {value!r} into {target}"
    return f"click {target}"


def _element_at(obs: dict, action: dict) -> dict | None:
    elements, i = obs["elements"], int(action["element"])
    return elements[i] if 0 <= i < len(elements) else None


def missing_items(info: dict) -> list[str]:
    """The goal items that do not hold (by name, else field, else selector), from a step's info."""
    goal, held = info.get("goal") or [], info.get("satisfied") or []
    return [str(g.get("name") or g.get("field") or g.get("selector")) for g, ok in zip(goal, held, strict=False) if not ok]


def episode_row(seed: int, fields: dict, info: dict, total: float, steps: int, truncated: bool, start: float,
                reached: float) -> dict:
    """One ``per_episode`` row of :func:`run_episodes` (``info``: the last step's)."""
    return {"seed": seed, "fields": fields, "success": bool(info["success"]), "reward": round(total, 6),
            "steps": steps, "step_limit": bool(info.get("step_limit")),
            "browser_crash": bool(truncated and info.get("browser_crashed")), "potential_start": round(start, 6),
            "potential_max": round(reached, 6)}


def summary(task: str, policy: str, rows: list[dict]) -> dict:
    """:func:`run_episodes`' result from its rows."""
    n = max(1, len(rows))
    return {
        "task": task,
        "policy": policy,
        "episodes": len(rows),
        "success_rate": sum(r["success"] for r in rows) / n,
        "mean_reward": round(sum(r["reward"] for r in rows) / n, 6),
        "mean_steps": sum(r["steps"] for r in rows) / n,
        "browser_crashes": sum(bool(r.get("browser_crash")) for r in rows),
        "per_episode": rows,
    }


def run_episodes(
    env: Any,
    policy: Policy,
    episodes: int,
    seed: int,
    on_episode: Callable[[dict], None] | None = None,
    reset_options: dict | None = None,
    trace: bool = False,
) -> dict:
    """Run ``episodes`` episodes, episode i on seed ``seed + i``.

    Args:
        env: the environment.
        policy: what acts.
        episodes: how many.
        seed: the first episode's seed.
        on_episode: called with each episode's row as it ends.
        reset_options: ``env.reset`` options for every episode, such as
            ``{"warm_start_p": 0.5}`` (episodes that start warm-started).
        trace: each row also lists its steps' ``actions`` in words (``describe_action``).

    Returns:
        ``{task, policy, episodes, success_rate, mean_reward, mean_steps, browser_crashes,
        per_episode}`` where ``per_episode`` rows are ``{seed, fields, success, reward, steps,
        step_limit, browser_crash, potential_start, potential_max}``: ``step_limit`` when the
        step limit ended it (a failure the env reports as terminated), ``browser_crash`` when
        the browser's death cut it short (the env truncates it, with ``info["browser_crashed"]``;
        a failure here, counted by ``browser_crashes`` so a success rate can be read with it),
        ``potential_start`` the share of goal items that held at reset and ``potential_max`` the
        largest share that held at once (``info["potential"]``, 0 when absent). With
        ``reset_options``, rows also name the goal items ``missing_start`` at reset.
    """
    rows = []
    for i in range(episodes):
        ep_seed = seed + i
        if hasattr(policy, "begin"):
            policy.begin(ep_seed)
        obs, info = env.reset(seed=ep_seed, options=dict(reset_options) if reset_options else None)
        fields = {f["key"]: f["value"] for f in obs["fields"]}
        total, steps, done = 0.0, 0, False
        start = float(info.get("potential", 0.0))
        missing = missing_items(info)
        truncated, reached = False, start
        actions: list[str] = []
        while not done:
            action = policy.act(env, obs, info)
            if trace:
                actions.append(describe_action(action, _element_at(obs, action), obs["fields"]))
            obs, reward, terminated, truncated, info = env.step(action)
            total += reward
            steps += 1
            done = terminated or truncated
            reached = max(reached, float(info.get("potential", 0.0)))
        row = episode_row(ep_seed, fields, info, total, steps, truncated, start, reached)
        if reset_options:
            row["missing_start"] = missing
        if trace:
            row["actions"] = actions
        rows.append(row)
        if on_episode is not None:
            on_episode(row)
    return summary(env.unwrapped.task.name, policy.name, rows)
