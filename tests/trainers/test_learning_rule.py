"""The learning rule against numbers worked out by hand on a two-transition batch.

The network is replaced by a linear Q over two actions (Q(s) = W s), so every value below can be
checked with pencil and paper: the double-DQN target, the clipped bootstrap, gamma ** n, the done
mask, the Huber loss and the Polyak sync.
"""

from __future__ import annotations

from types import SimpleNamespace

import pytest
import torch

from browser_env.rewards import potential_reward
from trainers.dqn import learner
from trainers.dqn.learner import sync_target, td_update
from trainers.run.config import DQNConfig


class LinearQ(torch.nn.Module):
    def __init__(self, weight):
        super().__init__()
        self.fc = torch.nn.Linear(2, 2, bias=False)
        with torch.no_grad():
            self.fc.weight.copy_(torch.tensor(weight, dtype=torch.float32))

    def prepare(self, batch):
        return None

    def forward(self, batch, inputs=None):
        return self.fc(batch)  # (B, 2): one Q per action


@pytest.fixture
def linear_heads(monkeypatch):
    # The composite Q of action row (element, kind, field) is column `element` of the linear Q.
    monkeypatch.setattr(learner, "collate", lambda obs: torch.stack(obs))
    monkeypatch.setattr(learner, "composite_q", lambda q, a: q.gather(1, a[:, :1]).squeeze(1))
    monkeypatch.setattr(learner, "best_composite_actions",
                        lambda q: torch.stack([q.argmax(1), torch.zeros(len(q), dtype=torch.long),
                                               torch.zeros(len(q), dtype=torch.long)], 1))
    monkeypatch.setattr(learner, "max_composite_q", lambda q: q.max(1).values)


class FixedBatch:
    """A replay buffer that always returns the same two transitions."""

    def sample(self, batch_size):
        t = lambda *rows: [torch.tensor(r, dtype=torch.float32) for r in rows]  # noqa: E731
        return SimpleNamespace(
            obs=t([1, 2], [0, 4]), next_obs=t([3, 1], [5, 6]),
            actions=torch.tensor([[1, 0, 0], [0, 0, 0]]),
            rewards=torch.tensor([0.5, -1.0]), dones=torch.tensor([0.0, 1.0]),
        )


def _update(double_q, value_clip):
    online, target = LinearQ([[1, 0], [0, 1]]), LinearQ([[0, 1], [1, 0]])  # Q(s) = s; Q_target(s) = reversed s
    opt = torch.optim.SGD(online.parameters(), lr=0.0)
    cfg = DQNConfig(gamma=0.9, n_steps=2, double_q=double_q, value_clip=value_clip, batch_size=2)
    return td_update(online, target, opt, FixedBatch(), cfg)


# q_taken = [2, 0]. Next state [3, 1]: online picks action 0, the target values it at 1 (max 3).
# Targets: 0.5 + 0.81 * v for the first; -1 for the second (done: no bootstrap). Huber, beta 1.
@pytest.mark.parametrize(("double_q", "value_clip", "loss"), [
    (True, 0.0, (0.5 * 0.69**2 + 0.5) / 2),     # 0.5 + 0.81 * 1 = 1.31
    (False, 0.0, (0.5 * 0.93**2 + 0.5) / 2),    # 0.5 + 0.81 * 3 = 2.93
    (False, 2.0, (0.5 * 0.12**2 + 0.5) / 2),    # 3 clipped to 2: 2.12
    (True, 0.5, (1.095 - 0.5 + 0.5) / 2),       # 1 clipped to 0.5: 0.905, outside Huber's beta
])
def test_td_update_matches_the_hand_computed_loss(linear_heads, double_q, value_clip, loss):
    out = _update(double_q, value_clip)
    assert out["losses/td_loss"] == pytest.approx(loss, abs=1e-6)
    assert out["losses/q_values"] == pytest.approx(1.0)


def test_td_update_moves_only_the_online_net_by_the_clipped_gradient(linear_heads):
    online, target = LinearQ([[1, 0], [0, 1]]), LinearQ([[0, 1], [1, 0]])
    opt = torch.optim.SGD(online.parameters(), lr=1.0)
    td_update(online, target, opt, FixedBatch(), DQNConfig(gamma=0.9, n_steps=2, batch_size=2, max_grad_norm=100.0))
    # dL/dQ_taken = [0.69, 1.0] / 2 (Huber: x inside beta, sign outside); dQ/dW row a = s.
    # Row 1 (action of the first): -0.345 * [1, 2]; row 0 (second): -0.5 * [0, 4].
    expected = torch.tensor([[1.0, -2.0], [-0.345, 1 - 0.69]])
    assert torch.allclose(online.fc.weight, expected, atol=1e-5)
    assert torch.equal(target.fc.weight, torch.tensor([[0.0, 1.0], [1.0, 0.0]]))


def test_polyak_sync_and_hard_copy():
    online, target = LinearQ([[4, 0], [0, 4]]), LinearQ([[0, 0], [0, 8]])
    sync_target(online, target, 0.25)
    assert torch.allclose(target.fc.weight, torch.tensor([[1.0, 0.0], [0.0, 7.0]]))
    sync_target(online, target, 1.0)
    assert torch.equal(target.fc.weight, online.fc.weight)


def test_potential_reward_is_gamma_times_the_potential_difference():
    assert potential_reward(0.25, 0.75, 0.9) == pytest.approx(0.45)
    assert potential_reward(0.5, 0.0, 0.9) == pytest.approx(-0.45)  # undoing a goal item costs what it gave
