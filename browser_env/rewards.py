"""Reward functions of the paper (section 3 and 4.2), as plain functions."""

from __future__ import annotations

STEP_PENALTY = -0.1
SUCCESS_REWARD = 1.0
FAILURE_REWARD = -1.0


def task_reward(done: bool, success: bool) -> float:
    """Sparse reward: +1/-1 on the step that ends the episode, -0.1 on every other step."""
    if not done:
        return STEP_PENALTY
    return SUCCESS_REWARD if success else FAILURE_REWARD


def potential_reward(potential: float, next_potential: float, gamma: float) -> float:
    """Potential-based shaping, R = gamma * (Potential(s') - Potential(s)) (section 4.2)."""
    return gamma * (next_potential - potential)
