"""Schedules of exploration and curricula, as plain functions of the env step."""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import TypeVar

import numpy as np

from trainers.checkpoint import Checkpoint, CheckpointError
from trainers.config import CurriculumConfig, DQNConfig

C = TypeVar("C", DQNConfig, CurriculumConfig)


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


LR_SCHEDULE_FIELDS = frozenset({"final_learning_rate", "lr_decay_start", "lr_decay_steps", "lr_corners"})
"""The DQNConfig fields of the learning-rate schedule."""


@functools.lru_cache(maxsize=16)
def lr_corners(config: DQNConfig) -> tuple[tuple[int, float], ...]:
    """The ``lr_corners`` of a config as (step, rate) pairs (parsed once per config).

    Raises:
        ValueError: a malformed list, steps not increasing after the decay's end, a rate not
            above 0, or corners without a decay of fixed length to follow.
    """
    if not config.lr_corners.strip():
        return ()
    try:
        items = config.lr_corners.replace(",", " ").split()
        corners = tuple((int(a), float(b)) for a, b in (item.split(":") for item in items))
    except ValueError:
        raise ValueError(f"--lr-corners {config.lr_corners!r}: expected STEP:RATE items apart by commas or spaces") from None
    if config.final_learning_rate <= 0 or config.lr_decay_steps <= 0:
        raise ValueError("--lr-corners follow the decay: give --final-learning-rate and --lr-decay-steps too")
    steps = [config.lr_decay_start + config.lr_decay_steps] + [c[0] for c in corners]
    if any(b <= a for a, b in zip(steps, steps[1:], strict=False)) or any(r <= 0 for _, r in corners):
        raise ValueError(f"--lr-corners {config.lr_corners!r}: steps must rise after the decay's end "
                         f"({steps[0]}) and rates be above 0")
    return corners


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


def same_learning_rates(a: DQNConfig, a_total: int, b: DQNConfig, b_total: int, step: int) -> bool:
    """Whether two schedules give every step from 0 to ``step`` the same step size.

    Both are piecewise linear with corners where a decay starts and ends, so agreeing at
    those corners and at both ends is agreeing everywhere in between.
    """
    corners = {0, step}
    for c, total in ((a, a_total), (b, b_total)):
        if c.final_learning_rate > 0:
            corners |= {c.lr_decay_start, c.lr_decay_start + (c.lr_decay_steps or total - c.lr_decay_start)}
            corners |= {t for t, _ in lr_corners(c)}
    return all(math.isclose(learning_rate(a, a_total, t), learning_rate(b, b_total, t), rel_tol=1e-9, abs_tol=1e-15)
               for t in corners if 0 <= t <= step)


def _saved(cls: type[C], saved: dict) -> C:
    """A config rebuilt from a checkpoint's dict; fields it lacks (written before they existed) take defaults."""
    known = {f.name for f in dataclasses.fields(cls)}
    return cls(**{k: v for k, v in saved.items() if k in known})


def resume_may_change(saved: dict, saved_total: int, config: DQNConfig, total: int,
                      step: int) -> dict[str, frozenset[str]] | None:
    """The DQN fields a resume at ``step`` may change: ``check_compatible``'s ``ignore``.

    Args:
        saved: the checkpoint's DQN config as a dict (fields it lacks take their defaults).
        saved_total: the --steps of the run piece that wrote the checkpoint.
        config: the DQN config the resumed run asks for.
        total: the resumed run's --steps.
        step: the checkpoint's env step.

    Returns:
        ``{"dqn": LR_SCHEDULE_FIELDS}`` when both learning-rate schedules gave every step so far
        the same step size (the resumed run is then the one the new flags give from scratch),
        else None (``check_compatible`` then names the fields that differ).

    Raises:
        CheckpointError: the flags are the same, but a decay that lasts until --steps would be
            stretched to a new --steps, changing the step sizes of steps already taken.
    """
    old = _saved(DQNConfig, saved)
    if same_learning_rates(old, saved_total, config, total, step):
        return {"dqn": LR_SCHEDULE_FIELDS}
    if old.final_learning_rate > 0 and all(getattr(old, f) == getattr(config, f)
                                           for f in (*LR_SCHEDULE_FIELDS, "learning_rate")):
        raise CheckpointError(
            f"the step size decays until --steps (lr_decay_steps 0), so continuing from step {step} to "
            f"{total} instead of {saved_total} would change the rates of steps already taken; pass "
            f"--lr-decay-steps {saved_total - old.lr_decay_start} to hold the final rate after the decay")
    return None


def resume_ignores(ckpt: Checkpoint, config: DQNConfig, total: int,
                   curriculum: CurriculumConfig | None = None) -> dict[str, frozenset[str]]:
    """Every config field a resume from ``ckpt`` may change: ``check_compatible``'s ``ignore``.

    The learning-rate schedule (``resume_may_change``, with the --steps of the piece that wrote
    the checkpoint; one saved without them ran to its end) and, given ``curriculum``, its mix
    (``curriculum_resume_ignores``).
    """
    step = int(ckpt.counters["global_step"])
    free = resume_may_change(ckpt.configs.get("dqn", {}), int(ckpt.extra.get("total_steps", step)), config, total,
                             step) or {}
    if curriculum is not None:
        free |= curriculum_resume_ignores(ckpt.configs.get("curriculum", {}), curriculum, step) or {}
    return free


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


MIX_FIELDS = frozenset({"mix_share", "mix_start"})
"""The CurriculumConfig fields of the mixture that keeps curriculum episodes after the ramp."""


def mix_begins(config: CurriculumConfig) -> float:
    """The env step from which a share of episodes keeps the curriculum (infinity: never)."""
    if config.kind == "none" or config.mix_share <= 0:
        return math.inf
    return config.mix_start or config.decay_steps


def curriculum_resume_ignores(saved: dict, config: CurriculumConfig, step: int) -> dict[str, frozenset[str]] | None:
    """The curriculum fields a resume at ``step`` may change: ``check_compatible``'s ``ignore``.

    The mixture may be added, removed or changed as long as neither the checkpoint's nor the
    new one had begun by ``step``: every episode so far then had the plan the new flags give.

    Args:
        saved: the checkpoint's curriculum config as a dict (fields it lacks take their defaults).
        config: the curriculum config the resumed run asks for.
        step: the checkpoint's env step.

    Returns:
        ``{"curriculum": MIX_FIELDS}`` when the mixtures agree on every step so far, else None.
    """
    old = _saved(CurriculumConfig, saved)
    same = (old.mix_share, mix_begins(old)) == (config.mix_share, mix_begins(config))
    return {"curriculum": MIX_FIELDS} if same or min(mix_begins(old), mix_begins(config)) >= step else None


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
