"""The DQN learner's pieces (paper Algorithm 2).

The TD update, the behaviour policy, n-step returns and the target-network sync;
``trainers.dqn.trainer.Trainer`` runs them in its loop.
"""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F

from agent import (
    QOutput,
    QWeb,
    best_composite_actions,
    collate,
    composite_q,
    max_composite_q,
    select_actions,
)
from trainers.dqn.replay import ReplayBuffer
from trainers.evaluation.policy import greedy_actions
from trainers.run.config import DQNConfig


def td_update(
    model: QWeb, target: QWeb, optimizer: torch.optim.Optimizer, rb: ReplayBuffer, config: DQNConfig
) -> dict[str, float]:
    """One gradient step on a replayed batch (Huber TD loss on the composite Q, equation 1).

    Returns:
        ``losses/td_loss`` and ``losses/q_values`` (mean composite Q of the taken actions).
    """
    sample = rb.sample(config.batch_size)
    batch, next_batch = collate(sample.obs), collate(sample.next_obs)
    q_taken = composite_q(model(batch), sample.actions)  # (B,)
    with torch.no_grad():
        # The weight-free part of the next batch's forward pass, computed once for both nets.
        next_inputs = target.prepare(next_batch)
        q_next = target(next_batch, next_inputs)
        if config.double_q:
            # Double DQN: the online net picks the best composite action, the target values it.
            next_actions = best_composite_actions(model(next_batch, next_inputs))  # (B, 3)
            next_value = composite_q(q_next, next_actions)  # (B,)
        else:
            next_value = max_composite_q(q_next)  # (B,)
        if config.value_clip > 0:
            next_value = next_value.clamp(-config.value_clip, config.value_clip)
        # Rewards are n-step sums; a non-final transition always spans exactly n_steps steps.
        discount = config.gamma ** config.n_steps
        td_target = sample.rewards + discount * (1.0 - sample.dones) * next_value
    loss = F.smooth_l1_loss(q_taken, td_target)
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(model.parameters(), config.max_grad_norm)
    optimizer.step()
    return {"losses/td_loss": loss.item(), "losses/q_values": q_taken.mean().item()}


def behaviour_actions(q: QOutput, config: DQNConfig, eps: float, gen: torch.Generator) -> torch.Tensor:
    """The exploring actions (B, 3), one row per observation of ``q``.

    "softmax" samples each level from softmax(Q / temperature) as Algorithm 2 does;
    "epsilon" takes a uniformly random allowed action with probability eps, else the
    greedy one (``DQNConfig.greedy``). A batch of one draws exactly the random numbers
    :func:`behaviour_action` does.
    """
    if config.exploration == "softmax":
        return select_actions(q, "softmax", temperature=config.temperature, generator=gen)
    if config.greedy == "hierarchical":
        return select_actions(q, "epsilon", epsilon=eps, generator=gen)
    explore = torch.rand(q.q_element.shape[0], generator=gen) < eps  # (B,)
    greedy = greedy_actions(q, "composite")  # (B, 3)
    if not explore.any():
        return greedy
    return torch.where(explore[:, None], select_actions(q, "epsilon", epsilon=1.0, generator=gen), greedy)


def behaviour_action(q: QOutput, config: DQNConfig, eps: float, gen: torch.Generator) -> torch.Tensor:
    """The exploring action (3,) for a batch-of-one ``QOutput`` (see :func:`behaviour_actions`)."""
    return behaviour_actions(q, config, eps, gen)[0]


class NStepAccumulator:
    """Turns one-step transitions into n-step ones (Sutton & Barto 7.1) before they are stored.

    A transition leaves once ``n`` later rewards are known, with their discounted sum and the
    observation ``n`` steps on; at an episode end every waiting transition leaves with the
    rewards up to the end and ``done`` (the target then needs no bootstrap, so one fixed
    ``gamma ** n`` discount is right for all the others).
    """

    def __init__(self, n: int, gamma: float) -> None:
        """Wait for ``n`` rewards (1 = plain one-step transitions)."""
        if n < 1:
            raise ValueError(f"n_steps must be >= 1, got {n}")
        self.n, self.gamma = n, gamma
        self.pending: list[tuple[Any, torch.Tensor, float]] = []

    def add(self, obs: Any, action: torch.Tensor, reward: float, next_obs: Any,
            done: bool) -> list[tuple[Any, torch.Tensor, float, Any, bool]]:
        """Take one step; returns the transitions ready for the replay buffer."""
        self.pending.append((obs, action, reward))
        ready = []
        while self.pending and (done or len(self.pending) >= self.n):
            ret = sum(r * self.gamma**i for i, (_, _, r) in enumerate(self.pending[: self.n]))
            o, a, _ = self.pending.pop(0)
            ready.append((o, a, ret, next_obs, done))
        return ready



@torch.no_grad()
def sync_target(model: torch.nn.Module, target: torch.nn.Module, tau: float) -> None:
    """Polyak update ``target <- tau * model + (1 - tau) * target`` (hard copy at tau 1)."""
    for p, tp in zip(model.parameters(), target.parameters(), strict=True):
        tp.mul_(1.0 - tau).add_(p, alpha=tau)


def set_learning_rate(optimizer: torch.optim.Optimizer, lr: float) -> None:
    """Set the step size of every parameter group (a scheduled rate, ``trainers.dqn.schedules.learning_rate``)."""
    for group in optimizer.param_groups:
        group["lr"] = lr
