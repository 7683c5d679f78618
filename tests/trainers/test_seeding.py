"""The three seed blocks: training, validation and test never share a page seed."""

from __future__ import annotations

import pytest

from trainers.run.seeding import (
    MAX_PAGE_SEED,
    MAX_RUN_SEED,
    TEST_SEED_BASE,
    TRAIN_SEED_STRIDE,
    VALIDATION_SEED_BASE,
    seed_block,
    test_seed,
    train_seed,
    validation_seed,
)


def test_every_legal_run_trains_below_the_validation_block():
    # The largest training seed of the largest legal run: still in the training block.
    last = train_seed(MAX_RUN_SEED - 1, TRAIN_SEED_STRIDE - 1)
    assert last < VALIDATION_SEED_BASE
    assert seed_block(last) == "training"
    assert seed_block(train_seed(10, 0)) == "training"  # the old README test block: run seed 10's episodes


def test_blocks_are_ordered_and_below_the_page_seed_limit():
    assert seed_block(validation_seed(0)) == "validation"
    assert seed_block(validation_seed(TEST_SEED_BASE - VALIDATION_SEED_BASE - 1)) == "validation"
    assert seed_block(test_seed(0)) == "test" and test_seed(0) == TEST_SEED_BASE
    assert test_seed(99_999) < MAX_PAGE_SEED


@pytest.mark.parametrize("bad", [
    lambda: train_seed(MAX_RUN_SEED, 0),
    lambda: train_seed(-1, 0),
    lambda: train_seed(0, TRAIN_SEED_STRIDE),
    lambda: validation_seed(TEST_SEED_BASE - VALIDATION_SEED_BASE),
    lambda: validation_seed(-1),
    lambda: test_seed(MAX_PAGE_SEED - TEST_SEED_BASE),
    lambda: seed_block(MAX_PAGE_SEED),
])
def test_indices_outside_a_block_are_refused(bad):
    with pytest.raises(ValueError):
        bad()
