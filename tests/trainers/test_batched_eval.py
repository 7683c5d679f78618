"""Batched greedy evaluation (``trainers.evaluation.batched``) gives what the one-page evaluation gives."""

from __future__ import annotations

import gymnasium
import pytest

import browser_env  # noqa: F401 - registers the qweb/* ids
from agent import QWebConfig
from trainers.dqn.collect import make_training_envs
from trainers.evaluation.batched import run_episodes_batched
from trainers.evaluation.policy import GreedyPolicy
from trainers.evaluation.rollout import run_episodes
from trainers.run.seeding import EVAL_SEED_BASE


@pytest.fixture(scope="module")
def half_trained(tmp_path_factory):
    """A fake-form policy 300 steps into training: it solves some episodes and fails others."""
    from trainers.dqn.trainer import Trainer
    from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig

    config = QWebConfig(vocab_size=200, embedding_dim=16, hidden_dim=32)
    dqn = DQNConfig(learning_starts=50, eval_interval=0, eval_episodes=1, checkpoint_interval=0, seed=0)
    trainer = Trainer("fake-form", config, dqn, RewardConfig(), CurriculumConfig(), total_steps=300,
                      out_dir=tmp_path_factory.mktemp("run"), progress=False)
    trainer.run()
    return lambda avoid_noops: GreedyPolicy(trainer.model, trainer.vocab, config, avoid_noops=avoid_noops)


@pytest.mark.parametrize(("task", "pages", "episodes", "avoid_noops"), [
    ("fake-form", 3, 11, True),  # more episodes than pages, and not a multiple: pages fall idle
    ("fake-form", 4, 2, False),  # fewer episodes than pages
    pytest.param("login-user", 3, 7, True, marks=pytest.mark.browser),
])
def test_batched_evaluation_equals_one_page_at_a_time(task, pages, episodes, avoid_noops, half_trained):
    if task == "fake-form":
        policy = half_trained(avoid_noops)
    else:  # the shipped login-user policy: an action sent to the wrong page would fail its episode
        from trainers.cli.common import make_policy

        policy = make_policy("pretrained:login-user", False)
    env = gymnasium.make(browser_env.env_id(task))
    try:
        alone = run_episodes(env, policy, episodes, EVAL_SEED_BASE)
    finally:
        env.close()
    envs = make_training_envs(browser_env.env_id(task), pages, {})
    try:
        together = run_episodes_batched(envs, policy, episodes, EVAL_SEED_BASE, alone["task"])
        again = run_episodes_batched(envs, policy, episodes, EVAL_SEED_BASE + 1, alone["task"])  # pages reused
    finally:
        envs.close()
    assert together["per_episode"] == alone["per_episode"]
    assert {k: v for k, v in together.items() if k != "per_episode"} == {
        k: v for k, v in alone.items() if k != "per_episode"}
    assert [r["seed"] for r in again["per_episode"]] == list(range(EVAL_SEED_BASE + 1, EVAL_SEED_BASE + 1 + episodes))
    if task == "fake-form" and episodes > pages:  # the episodes differ: a result given to another seed would show
        assert len({(r["success"], r["steps"], r["reward"]) for r in alone["per_episode"]}) > 1
    if task == "login-user":
        assert together["success_rate"] >= 0.8


def _eval_json(capsys, *argv: str) -> dict:
    import json

    from trainers.cli.main import main

    assert main(["eval", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.browser
@pytest.mark.parametrize("where", [
    ("--task", "login-user"),
    ("--form", "examples/forms/member-login.html", "--spec", "examples/forms/member-login.json"),
])
def test_qweb_eval_on_several_pages_gives_the_one_page_episodes(capsys, where):
    # The shipped login-user policy, on its task and on a hand-written form it was not trained on.
    one = _eval_json(capsys, *where, "--policy", "pretrained:login-user", "--episodes", "7")
    three = _eval_json(capsys, *where, "--policy", "pretrained:login-user", "--episodes", "7", "--num-envs", "3")
    assert three == one and len({r["seed"] for r in three["per_episode"]}) == 7


@pytest.mark.browser
def test_qweb_eval_warm_started_on_several_pages_names_what_was_missing(capsys):
    argv = ("--task", "login-user", "--policy", "pretrained:login-user", "--episodes", "5", "--warm-start-p", "0.5")
    assert _eval_json(capsys, *argv, "--num-envs", "2") == _eval_json(capsys, *argv)


def test_qweb_eval_on_several_pages_refuses_a_policy_that_acts_page_by_page(capsys):
    from trainers.cli.main import main

    assert main(["eval", "--task", "click-test", "--policy", "oracle", "--num-envs", "2"]) != 0
    err = capsys.readouterr().err.strip()
    assert "--num-envs 2 takes a checkpoint policy" in err and "\n" not in err
