"""MetaQWeb: RRND, the meta task env and the meta-trainer (which must never use the oracle)."""

from __future__ import annotations

import numpy as np
import pytest

from agent import QWebConfig
from agent.inet import INETConfig
from browser_env import make_env
from browser_env.env import WebEnv
from tests.trainers.conftest import element
from trainers.meta.inet_trainer import INETTrainer
from trainers.meta.rrnd import group_of, is_submit, knowledge_source, run_rrnd, task_knowledge
from trainers.meta.trainer import MetaGoal, MetaTaskEnv, MetaTrainer, locator, satisfied
from trainers.run.checkpoint import load_checkpoint
from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig
from trainers.run.metrics import read_metrics

TASK = "book-flight-form"


def test_knowledge_of_book_flight_comes_from_the_airport_list():
    knowledge = task_knowledge(TASK)
    assert set(knowledge) == {"from", "to", "date"}
    assert len(knowledge["from"]) == 2 * 913 and {"San Francisco", "SFO"} <= set(knowledge["from"])
    assert len(knowledge_source("january_2026_dates")) == 31
    with pytest.raises(ValueError):
        knowledge_source("nope")


def test_groups_submit_and_locators():
    els = (element(0, "div", parent=-1), element(1, "input", type="radio", name="c", id="r1"),
           element(2, "input", type="radio", name="c"), element(3, "ul", leaf=0),
           element(4, "li", parent=3, text="a"), element(5, "li", parent=3, text="b"),
           element(6, "button", text="Search", id="search"), element(7, "input", type="text", id="t"))
    assert group_of(1, els) == [1, 2] and group_of(4, els) == [4, 5] and group_of(7, els) == [7]
    assert is_submit(els[6]) and not is_submit(els[4]) and not is_submit(els[7])
    assert locator(1, els) == ("id", "r1") and locator(5, els) == ("path", (("div", 0), ("ul", 0), ("li", 1)))
    goals = [MetaGoal("t", "hello world", ("id", "t"), "value"), MetaGoal("x", "b", locator(5, els), "text")]
    assert satisfied(els, goals) == [False, True]
    filled = list(els)
    filled[7] = {**els[7], "value": "Hello, world"}
    assert satisfied(tuple(filled), goals) == [True, True]


@pytest.mark.browser
def test_rrnd_visits_every_element_once_and_never_submits():
    env = make_env(TASK)
    try:
        names = set(task_knowledge(TASK)["from"])
        for seed, leave_typed in ((0, 0.0), (1, 0.0), (2, 1.0), (3, 1.0)):
            obs, _ = env.reset(seed=seed)
            seen = {e["ref"] for e in obs["elements"]}
            result = run_rrnd(env, obs, np.random.default_rng(seed), task_knowledge(TASK), leave_typed=leave_typed)
            for before, _, _ in result.trajectory:
                seen |= {e["ref"] for e in before}
            seen |= {e["ref"] for e in result.goal}
            assert not result.ended
            assert len(result.acted) == len(set(result.acted))  # each element acted on at most once
            assert seen <= result.visited  # every element it ever saw was visited
            clicked = [before[a["element"]] for before, a, _ in result.trajectory]
            assert not any(e["id"] == "search" for e in clicked)
            values = {e["id"]: e["value"] for e in result.goal if e["tag"] == "input"}
            assert all(values[k] for k in ("flight-from", "flight-to", "datepicker")), values
            if leave_typed == 0.0:  # a menu entry was picked after typing a city or code
                assert values["flight-from"].endswith(")"), values
            else:  # the menu was left alone: the box keeps the typed name
                assert values["flight-from"] in names and values["flight-to"] in names, values
    finally:
        env.close()


@pytest.fixture(scope="module")
def inet_checkpoint(tmp_path_factory):
    """A small INET trained on oracle goals (the oracle is allowed here, before meta-training)."""
    out = tmp_path_factory.mktemp("inet")
    dqn = DQNConfig(learning_starts=30, batch_size=16, eval_interval=0, checkpoint_interval=0, exploration_fraction=0.5)
    INETTrainer(TASK, INETConfig(hidden_dim=32, embedding_dim=16), dqn, total_steps=300,
                out_dir=out, pool=30, eval_pool=20, progress=False).run()
    return out / "checkpoint.pt"


@pytest.fixture
def no_oracle(monkeypatch):
    """Make every way to the task's oracle raise."""
    def refuse(*args, **kwargs):
        raise AssertionError("the oracle was used")

    real_call = WebEnv._call

    def call(self, method, *args):
        if method in ("oracleAction", "runOracle"):
            refuse()
        return real_call(self, method, *args)

    monkeypatch.setattr(WebEnv, "oracle_action", refuse)
    monkeypatch.setattr(WebEnv, "_warm_start", refuse)
    monkeypatch.setattr(WebEnv, "_call", call)


@pytest.mark.browser
def test_meta_env_shows_inet_instruction_and_judges_its_goal(inet_checkpoint, no_oracle):
    env = MetaTaskEnv(TASK, inet_checkpoint)
    try:
        obs, info = env.reset(seed=4)
        page_values = {e["id"]: e["value"] for e in obs["elements"] if e["tag"] == "input"}
        assert not any(page_values.values())  # the initial state D0, not RRND's goal
        goal = {e["id"]: e["value"] for e in env.last_rrnd.goal if e["tag"] == "input"}
        fields = {f["key"]: f["value"] for f in obs["fields"]}
        assert fields == {"from": goal["flight-from"], "to": goal["flight-to"], "date": goal["datepicker"]}
        assert info["potential"] == 0.0 and info["instruction"] == [[k, v] for k, v in fields.items()]
        with pytest.raises(ValueError):
            env.reset(seed=4, options={"warm_start_p": 0.5})
        with pytest.raises(AssertionError, match="oracle"):  # the guard itself works
            env.web.oracle_action()
    finally:
        env.close()


@pytest.mark.browser
def test_meta_trainer_runs_end_to_end_without_the_oracle(inet_checkpoint, no_oracle, tmp_path):
    dqn = DQNConfig(learning_starts=20, eval_interval=40, eval_episodes=2, checkpoint_interval=40, log_interval=20)
    result = MetaTrainer(TASK, inet_checkpoint, QWebConfig(shallow=True), dqn, RewardConfig(), CurriculumConfig(),
                         total_steps=60, out_dir=tmp_path, progress=False).run()
    assert result.global_step == 60 and (tmp_path / "checkpoint.pt").exists() and (tmp_path / "learning_curve.png").exists()
    lines = read_metrics(tmp_path / "metrics.jsonl")
    assert any("eval/meta_success_rate" in line and "eval/success_rate" in line for line in lines)
    assert "meta" in result.eval
    meta_scores = [(line["eval/meta_success_rate"], line["eval/meta_mean_reward"]) for line in lines
                   if "eval/meta_success_rate" in line]
    # best.pt is chosen on INET's tasks (the original env's reward needs the oracle)
    assert tuple(load_checkpoint(tmp_path / "best.pt").extra["best_score"]) == max(meta_scores)
    with pytest.raises(ValueError):
        MetaTrainer(TASK, inet_checkpoint, QWebConfig(), dqn, RewardConfig(), CurriculumConfig(kind="warm-start"),
                    total_steps=10, out_dir=tmp_path / "x", progress=False)
    again = MetaTrainer(TASK, inet_checkpoint, QWebConfig(shallow=True), dqn, RewardConfig(), CurriculumConfig(),
                        total_steps=80, out_dir=tmp_path, resume=True, progress=False)
    assert again.global_step >= 40
    assert again.run().global_step == 80


@pytest.mark.browser
def test_qweb_train_meta_runs_and_resumes_from_the_command_line(inet_checkpoint, tmp_path):
    """``qweb train --trainer meta --inet CKPT`` trains, and ``--resume`` continues from the checkpoint alone."""
    from trainers.cli.main import main

    out = tmp_path / "meta"
    small = ["--set", "model.shallow=true", "--set", "dqn.learning_starts=10", "--set", "dqn.eval_interval=0",
             "--set", "dqn.eval_episodes=2", "--set", "dqn.exploration_steps=20", "--no-progress"]
    assert main(["train", "--trainer", "meta", "--inet", str(inet_checkpoint), "--task", TASK, "--steps", "30",
                 "--out", str(out), *small]) == 0
    ckpt = load_checkpoint(out / "checkpoint.pt")
    assert ckpt.counters["global_step"] == 30 and ckpt.extra["run"]["trainer"] == "meta"
    assert ckpt.extra["run"]["inet"] == str(inet_checkpoint)
    assert main(["train", "--out", str(out), "--resume", "--steps", "40", "--no-progress"]) == 0
    assert load_checkpoint(out / "checkpoint.pt").counters["global_step"] == 40
