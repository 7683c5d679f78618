"""The instruction generation environment of MetaQWeb (paper section 5.1) and its data.

## Description
A state is a goal DOM tree and one key of the task's instruction, sampled without
replacement from the keys of that goal's instruction (every key of a goal is asked once,
in random order, before the next goal). The agent must say which value the instruction
gives that key, by pointing at where the goal tree shows it.

## Action Space
``{"element": int, "attribute": int}``: copy attribute ``ATTRIBUTES[attribute]`` (tag, text,
value, id, class, name, type, placeholder) of element ``element`` of the goal tree as the
key's value.

## Observation Space
``{"key": str, "elements": tuple of element dicts}`` (elements as in docs/observation.md).

## Rewards
+1 when the generated value is right for the key, -1 otherwise (see :func:`value_correct`).

## Episode End
Every episode is one step: terminated after the action.

## Where the (goal, instruction) pairs come from
:func:`collect_pool` runs the web environment's own episodes in the browser: the task's
oracle acts until every non-terminal goal item holds (so the only action left is the final
submit, which is never taken), and the final element tree is the goal DOM, paired with the
episode's instruction fields. A pool is collected once and INET trains offline on it.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agent.encoding import ATTRIBUTES
from agent.vocab import tokenize

logger = logging.getLogger(__name__)

POOL_FORMAT = "qweb-instruction-pool"
CAUSES = ("wrong element", "wrong attribute")
"""Why a generated value is wrong: no attribute of the chosen element is right, or another one is."""


@dataclass
class InstructionSample:
    """One (goal DOM, instruction) pair from a web-environment episode."""

    task: str
    """Task the episode came from."""
    seed: int
    """Page seed of the episode."""
    elements: list[dict[str, Any]]
    """The goal element tree (element dicts; bbox as a list)."""
    fields: list[tuple[str, str]]
    """The episode's instruction as ordered (key, value) pairs."""
    goal_values: dict[str, list[str]] = field(default_factory=dict)
    """Per key, the string values its goal items require on the page (e.g. the full airport label)."""

    def accepted(self, key: str) -> list[str]:
        """The values counted right for ``key``: the instruction's, and what its goal items require."""
        return [v for k, v in self.fields if k == key] + self.goal_values.get(key, [])

    def right_pairs(self, key: str) -> set[tuple[int, int]]:
        """Every (element index, attribute index) whose value is right for ``key``."""
        accepted = self.accepted(key)
        return {
            (e, a)
            for e, el in enumerate(self.elements)
            for a, name in enumerate(ATTRIBUTES)
            if value_correct(str(el.get(name, "")), accepted)
        }


def value_correct(generated: str, accepted: list[str]) -> bool:
    """Whether a generated value is right: its tokens equal those of an accepted value.

    Tokens are the vocabulary's (lower case, punctuation dropped, numbers without leading
    zeros), so "01/05/2026" and "1/5/2026" agree. The accepted values are the instruction's
    value and the strings the key's goal items require on the page. For book-flight-form the
    instruction names an airport by city or code ("SFO") while From must hold the menu label
    "San Francisco, CA (SFO)"; the label is accepted because typed into From it selects that
    same airport, i.e. leads to the same goal. Empty values are never right.
    """
    words = tokenize(generated)
    return bool(words) and any(words == tokenize(v) for v in accepted)


def _plain(el: dict[str, Any]) -> dict[str, Any]:
    """An element dict with JSON-able values."""
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in el.items()}


def goal_values(goal: list[dict[str, Any]]) -> dict[str, list[str]]:
    """Per instruction key, the string ``equals`` of the goal items that realise it."""
    out: dict[str, list[str]] = {}
    for item in goal:
        key, want = item.get("field"), item.get("equals")
        accepted = want if isinstance(want, list) else [want]  # a value check may accept several
        for value in accepted:
            if key and isinstance(value, str) and value:
                out.setdefault(str(key), []).append(value)
    return out


def goal_sample(env: gym.Env, seed: int, max_steps: int | None = None) -> InstructionSample | None:
    """Run the oracle on episode ``seed`` up to (not including) the final submit.

    Returns:
        The goal tree and instruction, or None when the oracle could not reach every
        non-terminal goal item (the episode is skipped).
    """
    obs, info = env.reset(seed=seed)
    goal = info["goal"]
    todo = [i for i, g in enumerate(goal) if not g.get("terminal", False)]
    limit = max_steps or env.unwrapped.max_steps
    for _ in range(limit):
        if all(info["satisfied"][i] for i in todo):
            return InstructionSample(
                task=env.unwrapped.task.name, seed=seed, elements=[_plain(e) for e in obs["elements"]],
                fields=[(f["key"], f["value"]) for f in obs["fields"]], goal_values=goal_values(goal),
            )
        action = env.unwrapped.oracle_action()
        if action is None:
            break
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    logger.info("seed %d: oracle did not reach the goal before the submit; skipped", seed)
    return None


def collect_pool(task: str, seeds: list[int], element_cap: int = 100) -> list[InstructionSample]:
    """Collect (goal, instruction) pairs from the web environment's episodes, one per seed."""
    from browser_env import make_env

    env = make_env(task, element_cap=element_cap)
    try:
        samples = [goal_sample(env, s) for s in seeds]
    finally:
        env.close()
    return [s for s in samples if s is not None]


def save_pool(path: str | Path, samples: list[InstructionSample]) -> None:
    """Write a pool as JSON."""
    rows = [{"task": s.task, "seed": s.seed, "elements": [_plain(e) for e in s.elements],
             "fields": [list(f) for f in s.fields], "goal_values": s.goal_values} for s in samples]
    Path(path).write_text(json.dumps({"format": POOL_FORMAT, "samples": rows}))


def load_pool(path: str | Path) -> list[InstructionSample]:
    """Read a pool written by :func:`save_pool`.

    Raises:
        ValueError: when the file is not an instruction pool.
    """
    data = json.loads(Path(path).read_text())
    if not isinstance(data, dict) or data.get("format") != POOL_FORMAT:
        raise ValueError(f"{path} is not an instruction pool")
    return [InstructionSample(task=r["task"], seed=int(r["seed"]), elements=r["elements"],
                              fields=[tuple(f) for f in r["fields"]], goal_values=r.get("goal_values", {}))
            for r in data["samples"]]


def error_cause(sample: InstructionSample, key: str, element: int, attribute: int) -> str | None:
    """None when (element, attribute) is right for ``key``, else one of ``CAUSES``."""
    right = sample.right_pairs(key)
    if (element, attribute) in right:
        return None
    return "wrong attribute" if any(e == element for e, _ in right) else "wrong element"


class InstructionEnv(gym.Env):
    """One-step episodes of instruction generation over a pool (see the module docstring).

    Args:
        pool: the (goal, instruction) pairs.
        element_cap: the most elements of a goal tree (the element action's range).
    """

    metadata = {"render_modes": []}

    def __init__(self, pool: list[InstructionSample], element_cap: int = 100) -> None:
        if not pool:
            raise ValueError("an instruction environment needs at least one (goal, instruction) pair")
        self.pool = pool
        self.action_space = gym.spaces.Dict(
            {"element": gym.spaces.Discrete(element_cap), "attribute": gym.spaces.Discrete(len(ATTRIBUTES))})
        self.observation_space = gym.spaces.Dict({"key": gym.spaces.Text(64)})  # elements: see docs
        self._queue: list[tuple[int, str]] = []
        self._order: list[int] = []
        self._current: tuple[int, str] | None = None

    def _next_state(self) -> tuple[int, str]:
        if not self._queue:
            if not self._order:  # a new pass over the pool, in random order
                self._order = [int(i) for i in self.np_random.permutation(len(self.pool))]
            i = self._order.pop()
            keys = [k for k, _ in self.pool[i].fields]
            self._queue = [(i, keys[j]) for j in self.np_random.permutation(len(keys))]
        return self._queue.pop()

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """The next (goal, key) state."""
        if seed is not None:
            self._queue, self._order = [], []
        super().reset(seed=seed)
        self._current = self._next_state()
        i, key = self._current
        return {"key": key, "elements": tuple(self.pool[i].elements)}, {"sample": i, "key": key}

    def step(self, action: dict) -> tuple[dict, float, bool, bool, dict]:
        """Generate the key's value from the chosen element and attribute."""
        if self._current is None:
            raise RuntimeError("step() called before reset() or after the episode ended; call reset()")
        i, key = self._current
        self._current = None
        sample = self.pool[i]
        e, a = int(action["element"]), int(action["attribute"])
        generated = str(sample.elements[e].get(ATTRIBUTES[a], "")) if 0 <= e < len(sample.elements) else ""
        right = value_correct(generated, sample.accepted(key))
        info = {"success": right, "sample": i, "key": key, "generated": generated,
                "expected": sample.accepted(key), "cause": None if right else error_cause(sample, key, e, a)}
        obs = {"key": key, "elements": tuple(sample.elements)}
        return obs, 1.0 if right else -1.0, True, False, info
