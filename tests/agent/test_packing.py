"""agent.packing: the bucketed biLSTM layout and the split of trees into buckets."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import torch

from agent.packing import lstm_buckets, lstm_plan

CPU = torch.device("cpu")


def split_cost(lengths: list[int], ends: list[int], call_cost: int) -> int:
    starts = [0, *ends[:-1]]
    return sum((e - s) * lengths[s] + call_cost for s, e in zip(starts, ends, strict=True))


@pytest.mark.parametrize("seed", range(5))
def test_buckets_are_the_cheapest_split(seed: int) -> None:
    rng = np.random.default_rng(seed)
    lengths = sorted(rng.choice([3, 14, 16, 17, 40, 56], size=9).tolist(), reverse=True)
    ends = lstm_buckets(lengths, call_cost=30)
    assert ends[-1] == len(lengths) and ends == sorted(set(ends))
    every_split = (list(c) + [len(lengths)] for r in range(len(lengths))
                   for c in itertools.combinations(range(1, len(lengths)), r))
    assert split_cost(lengths, ends, 30) == min(split_cost(lengths, s, 30) for s in every_split)


def test_runs_read_each_tree_forwards_and_backwards_within_its_length() -> None:
    lengths = np.array([3, 0, 5, 1, 5] + [17] * 11)  # one bucket of 15 trees of up to 17 steps runs as (20, 16)
    plan = lstm_plan(lengths, CPU)
    assert plan.forward.shapes == [(20, 16)]
    k = int(lengths.sum())
    starts = np.cumsum(lengths) - lengths
    x = torch.arange(k + 1)  # row k: the padding row
    for run, reverse in ((plan.forward, False), (plan.backward, True)):
        slots = x[run.index]
        outputs = run.out.tolist()
        assert sorted(outputs) == sorted(set(outputs)) and len(outputs) == k  # every element once
        assert torch.equal(slots[run.out], torch.arange(k))  # each output slot reads its own element
        offset = 0
        for steps, trees in run.shapes:  # time-major buckets: column j is one tree, padding after it
            block = slots[offset:offset + steps * trees].reshape(steps, trees)
            offset += steps * trees
            for col in block.T.tolist():
                seq = [r for r in col if r != k]
                if not seq:  # a column added to round the shape up: padding only
                    continue
                assert col[len(seq):] == [k] * (steps - len(seq))
                tree = int(np.searchsorted(starts, seq[0], side="right") - 1) if not reverse else \
                    int(np.searchsorted(starts, seq[-1], side="right") - 1)
                expected = list(range(starts[tree], starts[tree] + lengths[tree]))
                assert seq == (expected[::-1] if reverse else expected)


def test_runs_at_one_element_read_only_up_to_it() -> None:
    lengths = np.array([4, 6, 2])
    plan = lstm_plan(lengths, CPU)
    elements = np.array([0, 3, 1])
    k = int(lengths.sum())
    x = torch.arange(k + 1)
    fwd, bwd = plan.at(elements, CPU)
    for run, expect in ((fwd, [[0], [4, 5, 6, 7], [10, 11]]), (bwd, [[3, 2, 1, 0], [9, 8, 7], [11]])):
        last = torch.cat([x[run.index], torch.tensor([-1])])[run.out].tolist()
        assert last == [seq[-1] for seq in expect]  # each tree's output is read at the element itself
        assert sum(t * b for t, b in run.shapes) >= sum(len(s) for s in expect)
