"""Argparse ``type=`` checks of the options that are no config field (``--steps``, ``--seed``, ...).

Config fields carry their ranges themselves (``trainers.run.config.bounded``); every other numeric
option of every ``qweb`` command takes one of these, so a value out of range is refused while
the command line is parsed, before anything starts, in one line (exit status 2).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from trainers.run.config import describe_range, in_range
from trainers.run.seeding import MAX_RUN_SEED

MAX_PAGE_SEED = 2**31 - 2
"""Highest episode seed of ``--seed`` (page seeds stay below 2**31, ``trainers.run.seeding``)."""
MAX_ELEMENT_CAP = 10_000
"""Most DOM elements an observation may keep (``--element-cap``)."""


def int_in(ge: int | None = None, le: int | None = None) -> Callable[[str], int]:
    """An argparse type: an integer within ``[ge, le]`` (either end open when None)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if not in_range(value, ge=ge, le=le):
            raise argparse.ArgumentTypeError(f"must be {describe_range(ge=ge, le=le)}, not {value}")
        return value

    parse.__name__ = "integer"
    return parse


def float_in(ge: float | None = None, gt: float | None = None, le: float | None = None) -> Callable[[str], float]:
    """An argparse type: a finite number within the bounds (``gt``: strictly above)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not in_range(value, ge=ge, gt=gt, le=le):
            raise argparse.ArgumentTypeError(f"must be {describe_range(ge=ge, gt=gt, le=le)}, not {value}")
        return value

    parse.__name__ = "number"
    return parse


env_steps = int_in(ge=1, le=10**9)
"""``--steps`` of the training commands."""
positive_int = int_in(ge=1)
"""Counts that must be at least 1: ``--steps``, ``--episodes``, ``--pool``."""
nonneg_int = int_in(ge=0)
"""Counts that may be 0: ``--oracle-steps``."""
episode_seed = int_in(ge=0, le=MAX_PAGE_SEED)
"""``--seed`` of the commands whose episode ``i`` uses seed ``SEED + i``."""
run_seed = int_in(ge=0, le=MAX_RUN_SEED - 1)
"""The seed of a training run (``DQNConfig.seed``), as ``qweb demo --seed`` passes it on."""
element_cap = int_in(ge=1, le=MAX_ELEMENT_CAP)
"""``--element-cap``."""
num_envs = int_in(ge=1, le=64)
"""``--num-envs`` of ``qweb bench`` (as ``DQNConfig.num_envs``)."""
probability = float_in(ge=0, le=1)
"""A probability: ``--warm-start-p``."""
positive_seconds = float_in(gt=0, le=7 * 24 * 3600)
"""A duration in seconds, above 0 and at most a week: ``qweb bench --seconds``."""
