"""The DQN learner's pieces (paper Algorithm 2).

The TD loss and update, the :class:`Learner` a trainer has (networks, optimizer, replay),
the behaviour policy, n-step returns and the target-network sync.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch
import torch.nn.functional as F

from agent import (
    ObsBatch,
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


def _q_of(net: torch.nn.Module, batch: Any, inputs: Any, actions: torch.Tensor) -> Any:
    """``net``'s Q output for reading the composite Q of ``actions`` (B, 3) only.

    QWeb then computes its heads for the acted-on element of each observation alone (B rows instead
    of every element); any other network (a test's stand-in) gives its whole output.
    """
    if isinstance(net, QWeb):
        return net(batch, inputs, elements=actions[:, 0])
    return net(batch, inputs)


def qweb_td_loss(model: QWeb, target: QWeb, sample: Any, config: DQNConfig) -> tuple[torch.Tensor, torch.Tensor]:
    """The Huber TD loss of QWeb's composite Q on a replayed batch (equation 1), and the Q of the taken actions.

    The target is double-DQN's when ``config.double_q`` (the online net picks, the target values),
    clipped to ``config.value_clip``, discounted by ``gamma ** n_steps`` (rewards are n-step sums)
    and masked by ``1 - done``. The batch is collated on the CPU and moved to the networks' device
    (a learner on a GPU: ``trainers.distributed``); on the CPU the moves are no-ops.
    """
    device = next(model.parameters()).device
    batch, next_batch = collate(sample.obs), collate(sample.next_obs)
    actions, rewards, dones = sample.actions, sample.rewards, sample.dones
    if device.type != "cpu":
        batch, next_batch = batch.to(device), next_batch.to(device)
        actions, rewards, dones = actions.to(device), rewards.to(device), dones.to(device)
    q_taken = composite_q(_q_of(model, batch, None, actions), actions)  # (B,)
    with torch.no_grad():
        # The weight-free part of the next batch's forward pass, computed once for both nets.
        next_inputs = target.prepare(next_batch)
        if config.double_q:
            # Double DQN: the online net picks the best composite action, the target values it.
            next_actions = best_composite_actions(model(next_batch, next_inputs))  # (B, 3)
            next_value = composite_q(_q_of(target, next_batch, next_inputs, next_actions), next_actions)  # (B,)
        else:
            next_value = max_composite_q(target(next_batch, next_inputs))  # (B,)
        if config.value_clip > 0:
            next_value = next_value.clamp(-config.value_clip, config.value_clip)
        # Rewards are n-step sums; a non-final transition always spans exactly n_steps steps.
        discount = config.gamma ** config.n_steps
        td_target = rewards + discount * (1.0 - dones) * next_value
    return F.smooth_l1_loss(q_taken, td_target), q_taken


def gradient_step(model: torch.nn.Module, optimizer: torch.optim.Optimizer, loss: torch.Tensor, q_taken: torch.Tensor,
                  max_grad_norm: float) -> dict[str, float]:
    """Backpropagate ``loss``, clip the gradient norm (as Stable-Baselines3 does) and step; returns the logged losses."""
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(model.parameters(), max_grad_norm)
    optimizer.step()
    return {"losses/td_loss": loss.item(), "losses/q_values": q_taken.mean().item()}


def td_update(
    model: QWeb, target: QWeb, optimizer: torch.optim.Optimizer, rb: ReplayBuffer, config: DQNConfig
) -> dict[str, float]:
    """One gradient step on a replayed batch (Huber TD loss on the composite Q, equation 1).

    Returns:
        ``losses/td_loss`` and ``losses/q_values`` (mean composite Q of the taken actions).
    """
    loss, q_taken = qweb_td_loss(model, target, rb.sample(config.batch_size), config)
    return gradient_step(model, optimizer, loss, q_taken, config.max_grad_norm)


LossFn = Callable[[torch.nn.Module, torch.nn.Module, Any, DQNConfig], tuple[torch.Tensor, torch.Tensor]]
"""``(model, target, sample, config) -> (loss, q of the taken actions)``: a learner's TD loss."""


class Learner:
    """What a DQN trainer has: the online and target networks, Adam, the replay buffer and the update count.

    Both trainers hold one: :class:`trainers.dqn.trainer.Trainer` with QWeb and
    :func:`qweb_td_loss`, INET training (``trainers.meta.inet_trainer``) with INET and its
    one-step loss. :meth:`after_step` is steps 3 to 5 of the loop (sample, update, sync target).

    Args:
        model: the online network.
        target: a second network of the same shape (its weights are copied from ``model``).
        dqn: the learner config (step size, buffer, intervals, seed).
        loss: the TD loss.
        fused: Adam's fused kernel (one pass over each tensor instead of ~10; measured on 2 cores:
            0.7 ms a step instead of 6-8 ms, most of it the 20000-row embedding table).
    """

    def __init__(self, model: torch.nn.Module, target: torch.nn.Module, dqn: DQNConfig, loss: LossFn,
                 fused: bool = True) -> None:
        self.model, self.target, self.dqn, self.loss = model, target, dqn, loss
        self.target.load_state_dict(self.model.state_dict())
        self.target.requires_grad_(False)
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=dqn.learning_rate, fused=fused)
        self.rb = ReplayBuffer(dqn.buffer_size, seed=dqn.seed)
        self.updates = 0

    def update(self) -> dict[str, float]:
        """One gradient step on a replayed batch."""
        loss, q_taken = self.loss(self.model, self.target, self.rb.sample(self.dqn.batch_size), self.dqn)
        self.updates += 1
        return gradient_step(self.model, self.optimizer, loss, q_taken, self.dqn.max_grad_norm)

    def after_step(self, global_step: int, learning_rate: float) -> dict[str, float] | None:
        """After env step ``global_step``: update every ``train_freq`` steps from ``learning_starts``, sync the target.

        Returns the last update's losses, or None when this step had no update.
        """
        dqn, last = self.dqn, None
        if global_step >= dqn.learning_starts and global_step % dqn.train_freq == 0:
            set_learning_rate(self.optimizer, learning_rate)
            for _ in range(dqn.gradient_steps):
                last = self.update()
        if global_step % dqn.target_update_interval == 0:
            sync_target(self.model, self.target, dqn.tau)
        return last

    def state(self) -> dict[str, Any]:
        """The networks' and the optimizer's state, as a checkpoint stores them."""
        return {"model": self.model.state_dict(), "target": self.target.state_dict(),
                "optimizer": self.optimizer.state_dict()}

    def load(self, model: dict, target: dict, optimizer: dict) -> None:
        """Take back what :meth:`state` gave (a checkpoint's model, target and optimizer)."""
        self.model.load_state_dict(model)
        self.target.load_state_dict(target)
        self.optimizer.load_state_dict(optimizer)


def match_prior(batch: ObsBatch) -> torch.Tensor:
    """(B, N, F) the best word match of each element with each field, 0-1 (the largest shallow feature)."""
    return batch.shallow.amax(-1).clamp(0.0, 1.0)


def _weighted(weights: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    """One index per row of ``weights`` (B, K), drawn in proportion; a row of zeros gets 0."""
    weights = weights.clone()
    weights[~(weights > 0).any(1), 0] = 1.0
    return torch.multinomial(weights, 1, generator=gen).squeeze(1)


def matched_random_actions(q: QOutput, prior: torch.Tensor, strength: float, gen: torch.Generator) -> torch.Tensor:
    """Random allowed actions (B, 3) that favour what the instruction names (``DQNConfig.explore_matches``).

    Level by level as :func:`agent.select_actions` draws them, each allowed choice weighted
    ``1 + strength * match``: an element by its best match with any field, typing (over
    clicking) by that match, the field typed by the element's match with it. With no match
    anywhere the draw is uniform over the allowed actions.
    """
    rows = torch.arange(prior.shape[0])
    best = prior.amax(-1)  # (B, N)
    element = _weighted(q.element_mask.float() * (1.0 + strength * best), gen)
    kind_w = q.kind_mask[rows, element].float()  # (B, 2)
    kind_w[:, 1] = kind_w[:, 1] * (1.0 + strength * best[rows, element])
    kind = _weighted(kind_w, gen)
    field = _weighted(q.field_mask.float() * (1.0 + strength * prior[rows, element]), gen)
    return torch.stack([element, kind, torch.where(kind == 1, field, torch.zeros_like(field))], 1)


def behaviour_actions(q: QOutput, config: DQNConfig, eps: float, gen: torch.Generator,
                      batch: ObsBatch | None = None) -> torch.Tensor:
    """The exploring actions (B, 3), one row per observation of ``q``.

    "softmax" samples each level from softmax(Q / temperature) as Algorithm 2 does;
    "epsilon" takes a random allowed action with probability eps, else the greedy one
    (``DQNConfig.greedy``): uniform, or favouring the instruction's matches
    (``DQNConfig.explore_matches``, less the uniform share ``explore_uniform``; needs ``batch``, the
    observations ``q`` is of). A batch of
    one draws exactly the random numbers :func:`behaviour_action` does.
    """
    if config.exploration == "softmax":
        return select_actions(q, "softmax", temperature=config.temperature, generator=gen)
    if config.explore_matches > 0 and batch is None:
        raise ValueError("explore_matches needs the observation batch the Q values are of")
    if config.greedy == "hierarchical" and config.explore_matches == 0:
        return select_actions(q, "epsilon", epsilon=eps, generator=gen)
    explore = torch.rand(q.q_element.shape[0], generator=gen) < eps  # (B,)
    greedy = select_actions(q, "greedy") if config.greedy == "hierarchical" else greedy_actions(q, "composite")
    if not explore.any():
        return greedy
    if config.explore_matches > 0:
        random = matched_random_actions(q, match_prior(batch), config.explore_matches, gen)
        if config.explore_uniform > 0:  # drawn only then: a run without it keeps its random numbers
            plain = torch.rand(q.q_element.shape[0], generator=gen) < config.explore_uniform
            random = torch.where(plain[:, None], select_actions(q, "epsilon", epsilon=1.0, generator=gen), random)
    else:
        random = select_actions(q, "epsilon", epsilon=1.0, generator=gen)
    return torch.where(explore[:, None], random, greedy)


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
