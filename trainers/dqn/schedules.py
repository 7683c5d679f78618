"""Schedules of exploration and curricula, as plain functions of the env step."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from trainers.run.config import CurriculumConfig, DQNConfig, lr_corners


def linear_schedule(start: float, end: float, duration: int, step: int) -> float:
    """Interpolate linearly from ``start`` to ``end`` over ``duration`` steps, then hold.

    Args:
        start: value at step 0.
        end: value from step ``duration`` on.
        duration: steps of the ramp; 0 or less means ``end`` at once.
        step: current step.

    Returns:
        The value at ``step``.
    """
    if duration <= 0:
        return end
    frac = min(max(step / duration, 0.0), 1.0)
    return start + frac * (end - start)


def exploration_eps(config: DQNConfig, total_steps: int, step: int) -> float:
    """Epsilon of the epsilon-greedy behaviour policy.

    It decays linearly over ``exploration_steps`` env steps (absolute, as presets give it), or
    when that is 0 over SB3's ``exploration_fraction`` of ``total_steps``.
    """
    duration = config.exploration_steps or int(config.exploration_fraction * total_steps)
    return linear_schedule(config.exploration_initial_eps, config.exploration_final_eps, duration, step)




def learning_rate(config: DQNConfig, total_steps: int, step: int) -> float:
    """Adam's step size at ``step``.

    ``learning_rate``; with ``final_learning_rate`` set, a linear decay to it that starts at
    ``lr_decay_start`` and lasts ``lr_decay_steps`` (0: until ``total_steps``, the run's
    --steps), then holds; ``lr_corners`` then lead it linearly through more (step, rate)
    points and hold the last.
    """
    if config.final_learning_rate <= 0 or step <= config.lr_decay_start:
        return config.learning_rate
    duration = config.lr_decay_steps or total_steps - config.lr_decay_start
    prev = (config.lr_decay_start + duration, config.final_learning_rate)
    if step <= prev[0]:
        return linear_schedule(config.learning_rate, config.final_learning_rate, duration, step - config.lr_decay_start)
    for corner in lr_corners(config):
        if step <= corner[0]:
            return linear_schedule(prev[1], corner[1], corner[0] - prev[0], step - prev[0])
        prev = corner
    return prev[1]


def resolve_schedules(config: DQNConfig, total_steps: int) -> DQNConfig:
    """The config with every schedule in absolute env steps, as a new run saves it.

    ``exploration_steps`` 0 becomes ``exploration_fraction`` of ``total_steps`` (the first
    ``--steps`` of the run) and a decay lasting "until --steps" (``lr_decay_steps`` 0) gets its
    length. A checkpoint then holds a run whose steps depend on nothing but the env step: a
    resume to more steps continues it, never re-plans it.
    """
    changes: dict[str, int] = {}
    if config.exploration_steps == 0:
        changes["exploration_steps"] = max(1, int(config.exploration_fraction * total_steps))
    if config.final_learning_rate > 0 and config.lr_decay_steps == 0:
        changes["lr_decay_steps"] = max(1, total_steps - config.lr_decay_start)
    return dataclasses.replace(config, **changes) if changes else config


def legacy_dqn_config(saved: dict, extra: dict) -> dict:
    """A checkpoint's DQN config dict written before schedules were absolute, made absolute.

    Such a run planned epsilon over ``exploration_fraction`` of its first piece's --steps
    (``extra["schedule_steps"]``) and a decay with ``lr_decay_steps`` 0 until the --steps of
    the piece that wrote the checkpoint (``extra["total_steps"]``).
    """
    if "exploration_steps" in saved:
        return saved
    out = dict(saved, exploration_steps=0)
    plan = int(extra.get("schedule_steps", extra.get("total_steps", 0)) or 0)
    if plan:
        frac = float(saved.get("exploration_fraction", DQNConfig.exploration_fraction))
        out["exploration_steps"] = max(1, int(frac * plan))
    total = int(extra.get("total_steps", 0) or 0)
    if float(saved.get("final_learning_rate", 0) or 0) > 0 and not saved.get("lr_decay_steps") and total:
        out["lr_decay_steps"] = max(1, total - int(saved.get("lr_decay_start", 0)))
    return out


def warm_start_p(config: CurriculumConfig, step: int) -> float:
    """Warm-start probability p at ``step``, 0 from ``decay_steps`` on.

    Paper section 4.3: "start p with a large number (such as 0.85) and gradually decay
    towards 0.0 over a predefined number of steps". ``linear``: from ``initial_p`` straight
    to 0. ``geometric``: Algorithm 1's "decrease p by a factor of d", counted per env step
    rather than per episode so that p depends on the step alone (as every schedule here
    does): ``p = initial_p * d**step`` with ``d`` chosen so that p is ``final_p`` at
    ``decay_steps``; after that the episodes start from the original page.
    """
    if config.p_decay == "linear" or config.initial_p == 0:
        return linear_schedule(config.initial_p, 0.0, config.decay_steps, step)
    if step >= config.decay_steps:
        return 0.0
    return config.initial_p * (config.final_p / config.initial_p) ** (step / config.decay_steps)


def goal_subset_size(config: CurriculumConfig, step: int, n_goal: int) -> int:
    """Goal simulation's K: 1 at step 0, growing linearly to all ``n_goal`` items.

    Args:
        config: the curriculum config (``decay_steps`` is the length of the ramp).
        step: current env step.
        n_goal: goal items of the episode.

    Returns:
        K in ``[1, n_goal]`` (``n_goal`` from ``decay_steps`` on; 0 when there are no items).
    """
    if n_goal <= 0:
        return 0
    k = linear_schedule(1.0, float(n_goal), config.decay_steps, step)
    return int(min(n_goal, max(1, round(k))))




def mix_begins(config: CurriculumConfig) -> float:
    """The env step from which a share of episodes keeps the curriculum (infinity: never)."""
    if config.kind == "none" or config.mix_share <= 0:
        return math.inf
    return config.mix_start or config.decay_steps


def _goal_subset(config: CurriculumConfig, k: int, n_goal: int, candidates: int, end: bool,
                 rng: np.random.Generator) -> dict:
    """Reset options of a goal-simulation episode whose sub-goal is ``k`` of ``candidates`` elements."""
    subset = sorted(int(i) for i in rng.choice(candidates, size=k, replace=False))
    narrow = config.subgoal_instruction == "subset"
    if narrow and subset == [n_goal]:
        # "Just submit" has no instruction of its own to show: draw one goal item instead.
        subset = [int(rng.integers(n_goal))]
    options: dict = {"goal_subset": [i for i in subset if i < n_goal]}
    if end:
        options["goal_subset_end"] = n_goal in subset
    if narrow:
        options["goal_subset_instruction"] = True
    return options


def curriculum_options(
    config: CurriculumConfig, step: int, n_goal: int, rng: np.random.Generator, end: bool = False
) -> tuple[dict, float]:
    """Reset options for the next training episode and the curriculum level.

    From ``mix_begins(config)`` on, a share ``mix_share`` of the episodes keeps the curriculum
    at a level drawn uniformly: warm-start p from (0, initial_p], goal-sim K from 1 to all but one.
    The draw uses ``rng`` only then, so the episodes before it are the same with or without it.

    Args:
        config: the curriculum config.
        step: current env step.
        n_goal: goal items of the task's episodes (used by goal simulation).
        rng: source of the random goal subset.
        end: goal simulation also counts the page's own end (its submit button, for a task
            whose goal items do not include it) as one of the elements a sub-goal is drawn
            from, as the paper's sub-goals are subsets of the page's elements: a sub-goal
            that holds it must be finished by the agent's own submit.

    Returns:
        ``(options, level)``: ``options`` for ``env.reset`` (empty when the curriculum is
        off or over) and the level to log (p for warm-start, K / candidates for goal-sim,
        0 for none).
    """
    mixed = step >= mix_begins(config) and rng.random() < config.mix_share
    if config.kind == "warm-start":
        p = config.initial_p * (1.0 - rng.random()) if mixed else warm_start_p(config, step)
        return ({"warm_start_p": p} if p > 0 else {}), p
    if config.kind == "goal-sim":
        candidates = n_goal + int(end and n_goal > 0)
        if mixed and candidates > 1:
            k = int(rng.integers(1, candidates))
        else:
            k = goal_subset_size(config, step, candidates)
        if k >= candidates:
            return {}, 1.0
        return _goal_subset(config, k, n_goal, candidates, end, rng), k / candidates
    return {}, 0.0


def check_curriculum(curriculum: CurriculumConfig, task: str, goal: list[dict]) -> None:
    """Refuse a curriculum on a page with nothing for the oracle to pre-solve or simulate.

    Its only goal item is the final click (click-button), or it has none (official pages): every
    episode would be the plain task, and the run would say nothing of it.
    """
    if curriculum.kind != "none" and not any(not g.get("terminal") for g in goal):
        raise ValueError(f"--curriculum {curriculum.kind} needs goal items the oracle can solve before "
                         f"the end, and {task} has none; train it with --curriculum none")
