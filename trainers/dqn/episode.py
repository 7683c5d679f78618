"""What the DQN trainer keeps per running episode, and what a finished run reports."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from agent import NoopMemory
from trainers.dqn.learner import NStepAccumulator


@dataclass
class TrainResult:
    """What a finished run reports."""

    global_step: int
    """Env steps taken in total (including before a resume)."""
    episodes: int
    """Training episodes finished."""
    eval: dict[str, Any]
    """The last greedy evaluation (``run_episodes`` output, without per_episode)."""
    timers: dict[str, float]
    """Cumulative seconds per activity."""
    out_dir: str
    """The run folder."""
    stopped_early: int | None = None
    """The env step where the stop rule (``DQNConfig.stop_success``) ended the run; None: it ran to the end."""


@dataclass
class Episode:
    """The running training episode of one env."""

    enc: Any
    """Encoded current observation."""
    potential: float
    """Potential of the current state (reward augmentation)."""
    level: float
    """Curriculum level it started with (p or K / n_goal)."""
    nstep: NStepAccumulator
    """Its transitions waiting for their n-step return."""
    reward: float = 0.0
    """Env reward so far."""
    length: int = 0
    """Steps so far."""
    noops: NoopMemory | None = None
    """Its no-ops so far (``DQNConfig.avoid_noops``)."""
    key: int = 0
    """``agent.page_key`` of the current observation (with ``noops``)."""
    seed: int = 0
    """Page seed it was reset with."""
    options: dict = field(default_factory=dict)
    """Reset options it was started with (the curriculum's)."""
    actions: list[list[int]] = field(default_factory=list)
    """Action rows taken so far (a stopped run replays them on resume)."""

    def replay_state(self) -> dict[str, Any]:
        """What a checkpoint keeps to bring the episode back (``Trainer.resume_running``)."""
        return {"seed": self.seed, "options": dict(self.options), "level": self.level, "actions": list(self.actions)}
