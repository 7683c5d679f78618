"""The one seeding helper of the trainers, plus RNG state capture for ``--resume``.

Seed scheme: three blocks of page seeds, defined here once and disjoint for every legal
run seed by construction (the field's protocol: train, choose on validation, test once).

- **training**: episode ``i`` of a run with seed ``S`` resets the env with page seed
  ``S * 1_000_000 + i`` (``S`` in ``[0, 1000)``, at most a million episodes a run), so
  runs with different seeds never share an episode; the block is ``[0, 1e9)``;
- **validation**: ``VALIDATION_SEED_BASE + j``, ``[1e9, 2e9)``: the periodic greedy
  evaluations, ``best.pt``, early stopping and every tuning choice. The same episodes for
  every evaluation of every run, so curves are comparable, and never seen in training;
- **test**: ``TEST_SEED_BASE + j``, ``[2e9, 2**31 - 1)``: read once, by a benchmark, after
  training. Nothing in training reads it; ``qweb eval`` defaults to it.

Page seeds stay below 2**31 (the env draws its own in ``[0, 2**31 - 1)``). Results made
before this scheme tested on ``10_000_000..``, which is run seed 10's training block;
their files say so (``LEGACY_TEST_SEED_BASE``).
"""

from __future__ import annotations

import json
import random
from typing import Any

import numpy as np
import torch

TRAIN_SEED_STRIDE = 1_000_000
MAX_RUN_SEED = 1000
VALIDATION_SEED_BASE = 1_000_000_000
TEST_SEED_BASE = 2_000_000_000
MAX_PAGE_SEED = 2**31 - 1
EVAL_SEED_BASE = VALIDATION_SEED_BASE
"""The periodic evaluations' block (the validation block; the older name)."""
LEGACY_TEST_SEED_BASE = 10_000_000
"""Where results made before the three-block scheme were tested (inside run seed 10's training block)."""


def train_seed(run_seed: int, episode: int) -> int:
    """Page seed of training episode ``episode`` of a run with seed ``run_seed``."""
    if not 0 <= run_seed < MAX_RUN_SEED:
        raise ValueError(f"run seed must be in [0, {MAX_RUN_SEED}), got {run_seed}")
    if not 0 <= episode < TRAIN_SEED_STRIDE:
        raise ValueError(f"a run has at most {TRAIN_SEED_STRIDE} episodes")
    return run_seed * TRAIN_SEED_STRIDE + episode


def validation_seed(index: int) -> int:
    """Page seed of validation episode ``index`` (disjoint from all training and test seeds)."""
    if not 0 <= index < TEST_SEED_BASE - VALIDATION_SEED_BASE:
        raise ValueError(f"validation episode index must be in [0, {TEST_SEED_BASE - VALIDATION_SEED_BASE}), got {index}")
    return VALIDATION_SEED_BASE + index


eval_seed = validation_seed
"""The periodic evaluations' seeds (the older name of :func:`validation_seed`)."""


def test_seed(index: int) -> int:
    """Page seed of test episode ``index`` (disjoint from all training and validation seeds)."""
    if not 0 <= index < MAX_PAGE_SEED - TEST_SEED_BASE:
        raise ValueError(f"test episode index must be in [0, {MAX_PAGE_SEED - TEST_SEED_BASE}), got {index}")
    return TEST_SEED_BASE + index


test_seed.__test__ = False  # a helper, not a pytest test


def seed_block(seed: int) -> str:
    """Which block a page seed falls in: ``training``, ``validation`` or ``test``."""
    if not 0 <= seed < MAX_PAGE_SEED:
        raise ValueError(f"page seeds are in [0, {MAX_PAGE_SEED}), got {seed}")
    if seed < VALIDATION_SEED_BASE:
        return "training"
    return "validation" if seed < TEST_SEED_BASE else "test"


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
