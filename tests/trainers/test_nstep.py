"""n-step transitions (DQNConfig.n_steps) and the clipped bootstrap."""

from __future__ import annotations

import pytest
import torch

from trainers.dqn.learner import NStepAccumulator


def test_nstep_sums_discounted_rewards_and_flushes_at_episode_end() -> None:
    acc = NStepAccumulator(3, 0.5)
    a = torch.zeros(3, dtype=torch.long)
    assert acc.add("s0", a, 1.0, "s1", False) == []
    assert acc.add("s1", a, 2.0, "s2", False) == []
    (first,) = acc.add("s2", a, 4.0, "s3", False)
    assert first[0] == "s0" and first[2] == pytest.approx(1 + 0.5 * 2 + 0.25 * 4)
    assert first[3] == "s3" and first[4] is False
    ready = acc.add("s3", a, 8.0, "s3", True)
    assert [(o, r, nxt, d) for o, _, r, nxt, d in ready] == [
        ("s1", pytest.approx(2 + 0.5 * 4 + 0.25 * 8), "s3", True),
        ("s2", pytest.approx(4 + 0.5 * 8), "s3", True),
        ("s3", pytest.approx(8.0), "s3", True),
    ]
    assert acc.pending == []


def test_one_step_is_the_plain_transition() -> None:
    acc = NStepAccumulator(1, 0.9)
    a = torch.zeros(3, dtype=torch.long)
    assert [t[2] for t in acc.add("s0", a, -0.1, "s1", False)] == [-0.1]
    with pytest.raises(ValueError):
        NStepAccumulator(0, 0.9)
