"""Exploration and curriculum schedules, and the seed scheme."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from trainers.dqn.schedules import (
    curriculum_options,
    exploration_eps,
    goal_subset_size,
    learning_rate,
    legacy_dqn_config,
    resolve_schedules,
    warm_start_p,
)
from trainers.run.config import CurriculumConfig, DQNConfig
from trainers.run.seeding import EVAL_SEED_BASE, eval_seed, train_seed


def test_warm_start_p_decays_linearly_to_zero():
    cfg = CurriculumConfig(kind="warm-start", initial_p=0.85, decay_steps=1000)
    ps = [warm_start_p(cfg, s) for s in range(0, 1500, 50)]
    assert ps[0] == pytest.approx(0.85)
    assert warm_start_p(cfg, 500) == pytest.approx(0.425)
    assert warm_start_p(cfg, 1000) == 0.0 and warm_start_p(cfg, 10_000) == 0.0
    assert all(a >= b for a, b in zip(ps, ps[1:], strict=False))


def test_warm_start_p_decays_geometrically_then_drops_to_zero():
    # Algorithm 1's "decrease p by a factor of d": the same ratio between any two steps equally far apart.
    cfg = CurriculumConfig(kind="warm-start", initial_p=0.8, decay_steps=1000, p_decay="geometric", final_p=0.05)
    ps = [warm_start_p(cfg, s) for s in range(0, 1000, 100)]
    assert ps[0] == pytest.approx(0.8)
    assert warm_start_p(cfg, 500) == pytest.approx(0.2)  # sqrt(0.8 * 0.05)
    assert warm_start_p(cfg, 999) == pytest.approx(0.05, rel=0.01)
    ratios = [b / a for a, b in zip(ps, ps[1:], strict=False)]
    assert ratios == pytest.approx([(0.05 / 0.8) ** 0.1] * 9)
    assert warm_start_p(cfg, 1000) == 0.0 and warm_start_p(cfg, 5000) == 0.0  # the original task from then on
    # Its ramp spends more steps at a small p than the linear one does.
    linear = dataclasses.replace(cfg, p_decay="linear")
    assert sum(warm_start_p(cfg, s) < 0.2 for s in range(1000)) > 1.5 * sum(warm_start_p(linear, s) < 0.2 for s in range(1000))


@pytest.mark.parametrize("final_p", [0.0, 0.9, -0.1])
def test_geometric_decay_refuses_a_final_p_outside_its_range(final_p):
    with pytest.raises(ValueError, match="final_p must be within"):
        CurriculumConfig(kind="warm-start", initial_p=0.85, p_decay="geometric", final_p=final_p)
    if 0 <= final_p <= 1:
        CurriculumConfig(kind="warm-start", initial_p=0.85, final_p=final_p)  # linear ignores it
    else:  # no probability at all: refused whatever the decay
        with pytest.raises(ValueError, match=r"final_p must be within \[0, 1\]"):
            CurriculumConfig(kind="warm-start", initial_p=0.85, final_p=final_p)


@pytest.mark.parametrize("n_goal", [1, 2, 3, 7])
def test_goal_subset_grows_from_one_to_all(n_goal):
    cfg = CurriculumConfig(kind="goal-sim", decay_steps=900)
    ks = [goal_subset_size(cfg, s, n_goal) for s in range(0, 1200, 10)]
    assert ks[0] == 1
    assert goal_subset_size(cfg, 900, n_goal) == n_goal
    assert all(1 <= k <= n_goal for k in ks)
    assert all(a <= b for a, b in zip(ks, ks[1:], strict=False))
    if n_goal == 7:
        assert goal_subset_size(cfg, 450, 7) == 4  # halfway: 1 + 0.5 * 6


def test_curriculum_options():
    rng = np.random.default_rng(0)
    warm = CurriculumConfig(kind="warm-start", decay_steps=100)
    assert curriculum_options(warm, 0, 3, rng) == ({"warm_start_p": pytest.approx(0.85)}, pytest.approx(0.85))
    assert curriculum_options(warm, 100, 3, rng) == ({}, 0.0)  # curriculum over: plain episodes
    goal = CurriculumConfig(kind="goal-sim", decay_steps=100)
    subsets = [curriculum_options(goal, 0, 5, rng)[0]["goal_subset"] for _ in range(50)]
    assert all(len(s) == 1 and 0 <= s[0] < 5 for s in subsets)
    assert len({s[0] for s in subsets}) == 5  # random items, not always the first
    opts, level = curriculum_options(goal, 60, 5, rng)
    assert len(opts["goal_subset"]) == 3 == len(set(opts["goal_subset"])) and level == pytest.approx(0.6)
    assert curriculum_options(goal, 100, 5, rng) == ({}, 1.0)
    assert curriculum_options(CurriculumConfig(), 0, 5, rng) == ({}, 0.0)


def test_epsilon_follows_exploration_fraction():
    cfg = DQNConfig(exploration_initial_eps=1.0, exploration_final_eps=0.1, exploration_fraction=0.5)
    assert exploration_eps(cfg, 1000, 0) == 1.0
    assert exploration_eps(cfg, 1000, 250) == pytest.approx(0.55)
    assert exploration_eps(cfg, 1000, 500) == pytest.approx(0.1) == exploration_eps(cfg, 1000, 999)


def test_learning_rate_is_constant_then_decays_linearly_then_holds():
    constant = DQNConfig(learning_rate=1e-3)
    assert learning_rate(constant, 1000, 999) == 1e-3
    to_end = DQNConfig(learning_rate=1e-3, final_learning_rate=1e-4, lr_decay_start=600)
    assert learning_rate(to_end, 1000, 600) == 1e-3
    assert learning_rate(to_end, 1000, 800) == pytest.approx(5.5e-4)
    assert learning_rate(to_end, 1000, 1000) == pytest.approx(1e-4)
    held = dataclasses.replace(to_end, lr_decay_steps=400)
    assert learning_rate(held, 5000, 800) == pytest.approx(5.5e-4) and learning_rate(held, 5000, 3000) == pytest.approx(1e-4)


def test_a_new_run_saves_its_schedules_in_absolute_steps():
    cfg = DQNConfig(exploration_fraction=0.5, final_learning_rate=1e-4, lr_decay_start=600)
    resolved = resolve_schedules(cfg, 1000)
    assert (resolved.exploration_steps, resolved.lr_decay_steps) == (500, 400)
    # the resolved run is the same run at its own length, and does not stretch when continued
    for step in (0, 250, 500, 800, 1000):
        assert exploration_eps(resolved, 5000, step) == exploration_eps(cfg, 1000, step)
        assert learning_rate(resolved, 5000, step) == learning_rate(cfg, 1000, step)
    assert learning_rate(resolved, 5000, 3000) == pytest.approx(1e-4)
    assert resolve_schedules(resolved, 9999) == resolved  # absolute already: unchanged


def test_a_checkpoint_from_before_absolute_schedules_keeps_its_plan():
    saved = dataclasses.asdict(DQNConfig(exploration_fraction=0.5, final_learning_rate=1e-4, lr_decay_start=600))
    del saved["exploration_steps"]
    fixed = legacy_dqn_config(saved, {"schedule_steps": 400, "total_steps": 1000})
    assert (fixed["exploration_steps"], fixed["lr_decay_steps"]) == (200, 400)


def test_corners_after_the_decay_lead_the_rate_on_and_hold_the_last():
    held = DQNConfig(learning_rate=1e-3, final_learning_rate=1e-4, lr_decay_start=600, lr_decay_steps=400)
    more = dataclasses.replace(held, lr_corners="2000:1e-4,3000:1e-5")
    assert learning_rate(dataclasses.replace(held, lr_corners="2000:1e-4 3000:1e-5"), 5000, 2500) == pytest.approx(5.5e-5)
    assert learning_rate(more, 5000, 800) == pytest.approx(5.5e-4)  # the decay is unchanged
    assert learning_rate(more, 5000, 1500) == pytest.approx(1e-4)  # held until the first corner
    assert learning_rate(more, 5000, 2500) == pytest.approx(5.5e-5)
    assert learning_rate(more, 5000, 3000) == pytest.approx(1e-5) == learning_rate(more, 5000, 9000)


@pytest.mark.parametrize("corners, message", [
    ("2000", "expected STEP:RATE"),
    ("2000:x", "expected STEP:RATE"),
    ("900:1e-5", "steps must rise after the decay's end"),  # the decay ends at 1000
    ("2000:1e-5,1500:1e-6", "steps must rise"),
    ("2000:0", "rates be above 0"),
])
def test_malformed_corners_are_refused_when_the_config_is_made(corners, message):
    with pytest.raises(ValueError, match=message):
        DQNConfig(final_learning_rate=1e-4, lr_decay_start=600, lr_decay_steps=400, lr_corners=corners)
    with pytest.raises(ValueError, match="give --final-learning-rate and --lr-decay-steps"):
        DQNConfig(final_learning_rate=1e-4, lr_decay_start=600, lr_corners="2000:1e-5")  # decay until --steps


def test_training_and_evaluation_seeds_are_disjoint():
    largest_train = train_seed(999, 999_999)
    assert largest_train < EVAL_SEED_BASE == eval_seed(0) < eval_seed(10_000) < 2**31 - 1
    assert train_seed(1, 0) > train_seed(0, 999_999)  # runs with other seeds share no episode
    with pytest.raises(ValueError):
        train_seed(1000, 0)


def test_goal_simulation_can_draw_the_pages_own_end():
    rng = np.random.default_rng(0)
    goal = CurriculumConfig(kind="goal-sim", decay_steps=90, subgoal_instruction="full")
    drawn = [curriculum_options(goal, 0, 3, rng, end=True)[0] for _ in range(80)]
    assert all(len(o["goal_subset"]) + o["goal_subset_end"] == 1 for o in drawn)  # K = 1 of 3 items + the end
    assert 10 < sum(o["goal_subset_end"] for o in drawn) < 40  # the end is one of 4 candidates
    opts, level = curriculum_options(goal, 60, 3, rng, end=True)  # K = 1 + 60/90 * 3 = 3 of 4
    assert len(opts["goal_subset"]) + opts["goal_subset_end"] == 3 and level == pytest.approx(0.75)
    assert curriculum_options(goal, 90, 3, rng, end=True) == ({}, 1.0)  # K = 4: the whole task


def test_goal_simulation_with_the_sub_instruction_never_draws_submit_alone():
    rng = np.random.default_rng(0)
    goal = CurriculumConfig(kind="goal-sim", decay_steps=90)  # subgoal_instruction="subset", the default
    drawn = [curriculum_options(goal, 0, 3, rng, end=True)[0] for _ in range(80)]
    assert all(o["goal_subset_instruction"] for o in drawn)
    assert all(len(o["goal_subset"]) == 1 and not o["goal_subset_end"] for o in drawn)  # K = 1: one item to show
    later = [curriculum_options(goal, 30, 3, rng, end=True)[0] for _ in range(80)]  # K = 2 of 4
    assert any(o["goal_subset_end"] for o in later) and all(o["goal_subset"] for o in later)


def test_mix_keeps_a_share_of_curriculum_episodes_after_the_ramp():
    rng = np.random.default_rng(0)
    warm = CurriculumConfig(kind="warm-start", decay_steps=100, mix_share=0.25)
    assert all(curriculum_options(warm, 99, 3, rng)[1] == pytest.approx(0.0085) for _ in range(20))  # ramp: no mix
    ps = [curriculum_options(warm, 500, 3, rng)[1] for _ in range(400)]
    kept = [p for p in ps if p > 0]
    assert 70 < len(kept) < 130  # about a quarter
    assert max(kept) <= 0.85 and min(kept) < 0.2 and max(kept) > 0.65  # p uniform over (0, initial_p]
    goal = CurriculumConfig(kind="goal-sim", decay_steps=100, mix_share=0.5, mix_start=300)
    assert all(curriculum_options(goal, 200, 3, rng, end=True) == ({}, 1.0) for _ in range(20))  # before mix_start
    drawn = [curriculum_options(goal, 300, 3, rng, end=True) for _ in range(400)]
    subgoals = [o for o, level in drawn if level < 1]
    assert 150 < len(subgoals) < 250
    sizes = {len(o["goal_subset"]) + o["goal_subset_end"] for o in subgoals}
    assert sizes == {1, 2, 3}  # K from 1 to all but one of the 4 candidates


