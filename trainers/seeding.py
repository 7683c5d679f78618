"""The one seeding helper of the trainers, plus RNG state capture for ``--resume``.

Seed scheme (documented here once, used by ``dqn`` and ``evaluate``):

- training episode ``i`` of a run with seed ``S`` resets the env with page seed
  ``S * 1_000_000 + i`` (``S`` in ``[0, 1000)``, at most a million episodes a run), so
  runs with different seeds never share an episode;
- the periodic greedy evaluation uses the fixed held-out block ``EVAL_SEED_BASE + j``
  (``j < eval_episodes``), above every training seed: the same episodes for every
  evaluation of every run, so curves are comparable, and never seen in training.

Page seeds stay below 2**31 (the env draws its own in ``[0, 2**31 - 1)``).
"""

from __future__ import annotations

import json
import random
from typing import Any

import numpy as np
import torch

TRAIN_SEED_STRIDE = 1_000_000
MAX_RUN_SEED = 1000
EVAL_SEED_BASE = 1_000_000_000


def train_seed(run_seed: int, episode: int) -> int:
    """Page seed of training episode ``episode`` of a run with seed ``run_seed``."""
    if not 0 <= run_seed < MAX_RUN_SEED:
        raise ValueError(f"run seed must be in [0, {MAX_RUN_SEED}), got {run_seed}")
    if not 0 <= episode < TRAIN_SEED_STRIDE:
        raise ValueError(f"a run has at most {TRAIN_SEED_STRIDE} episodes")
    return run_seed * TRAIN_SEED_STRIDE + episode


def eval_seed(index: int) -> int:
    """Page seed of held-out evaluation episode ``index`` (disjoint from all training seeds)."""
    return EVAL_SEED_BASE + index


def seed_everything(seed: int) -> tuple[torch.Generator, np.random.Generator]:
    """Seed Python, NumPy and torch globally and make the run's own generators.

    Args:
        seed: the run seed.

    Returns:
        ``(torch_generator, numpy_generator)``: the torch one drives action sampling, the
        NumPy one curriculum draws (goal subsets).
    """
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    return gen, np.random.default_rng([seed, 1])


def capture_rng(gen: torch.Generator, np_rng: np.random.Generator) -> dict[str, Any]:
    """RNG states as tensors and JSON strings (loadable with ``weights_only``)."""
    return {
        "torch": torch.get_rng_state(),
        "generator": gen.get_state(),
        "python": json.dumps(random.getstate()),
        "numpy_global": json.dumps(_np_global_state()),
        "numpy": json.dumps(np_rng.bit_generator.state),
    }


def restore_rng(state: dict[str, Any], gen: torch.Generator, np_rng: np.random.Generator) -> None:
    """Inverse of :func:`capture_rng`."""
    torch.set_rng_state(state["torch"])
    gen.set_state(state["generator"])
    version, internal, gauss = json.loads(state["python"])
    random.setstate((version, tuple(internal), gauss))
    name, keys, pos, has_gauss, cached = json.loads(state["numpy_global"])
    np.random.set_state((name, np.asarray(keys, dtype=np.uint32), pos, has_gauss, cached))
    np_rng.bit_generator.state = json.loads(state["numpy"])


def _np_global_state() -> list[Any]:
    name, keys, pos, has_gauss, cached = np.random.get_state()
    return [name, keys.tolist(), int(pos), int(has_gauss), float(cached)]
