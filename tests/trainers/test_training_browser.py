"""Real training in headless Chromium: it learns, and its checkpoint evaluates and records."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest
import torch

from agent import QWebConfig
from browser_env import make_env
from trainers.dqn.trainer import Trainer
from trainers.evaluation.policy import make_checkpoint_policy
from trainers.evaluation.record import record
from trainers.evaluation.rollout import RandomPolicy, run_episodes
from trainers.run.checkpoint import load_checkpoint
from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig
from trainers.run.seeding import EVAL_SEED_BASE

pytestmark = pytest.mark.browser

EVAL_EPISODES = 30


@pytest.fixture(scope="module")
def enter_text_run(tmp_path_factory):
    """800 steps on enter-text (about 30 s; 100% greedy success from step ~500 when measured)."""
    out = tmp_path_factory.mktemp("enter-text")
    dqn = DQNConfig(eval_interval=400, eval_episodes=EVAL_EPISODES, checkpoint_interval=400, seed=0)
    result = Trainer("enter-text", QWebConfig(), dqn, RewardConfig(), CurriculumConfig(), total_steps=800,
                     out_dir=out, progress=False).run()
    return out, result


def test_enter_text_learns_far_beyond_random(enter_text_run):
    _, result = enter_text_run
    env = make_env("enter-text")
    try:
        random_rate = run_episodes(env, RandomPolicy(), EVAL_EPISODES, EVAL_SEED_BASE)["success_rate"]
    finally:
        env.close()
    assert result.eval["episodes"] == EVAL_EPISODES
    assert result.eval["success_rate"] >= random_rate + 0.5, (result.eval, random_rate)


def test_checkpoint_evaluates_like_the_trained_net(enter_text_run):
    out, result = enter_text_run
    env = make_env("enter-text")
    try:
        again = run_episodes(env, make_checkpoint_policy(out / "checkpoint.pt"), EVAL_EPISODES, EVAL_SEED_BASE)
    finally:
        env.close()
    assert again["success_rate"] == result.eval["success_rate"]
    assert again["mean_reward"] == result.eval["mean_reward"]


def test_record_writes_screenshots_trace_and_report(enter_text_run, tmp_path):
    out, _ = enter_text_run
    env = make_env("enter-text")
    try:
        rows = record(env, make_checkpoint_policy(out / "checkpoint.pt"), 1, tmp_path, seed=EVAL_SEED_BASE)
    finally:
        env.close()
    folder = tmp_path / rows[0]["folder"]
    trace = [json.loads(line) for line in (folder / "trace.jsonl").read_text().splitlines()]
    assert len(trace) == rows[0]["steps"] >= 1
    for step in trace:
        assert (folder / step["screenshot"]).read_bytes()[:4] == b"\x89PNG"
        assert step["q_top"]["element"] and step["elements"] and step["instruction"]["fields"]
        # The greedy action is the best composite one, whatever the element head alone ranks first.
        best = step["q_top"]["action"][0]
        assert best["index"] == step["action"]["element"] and best["label"].startswith(("click ", "type "))
        assert {"reward", "potential", "action"} <= set(step)
    report = (folder / "report.html").read_text()
    assert report.count("data:image/png;base64,") == len(trace) + 1  # every step and the final page
    x, y, w, h = trace[0]["element_bbox"]
    assert f"left:{x}px;top:{y}px;width:{w}px;height:{h}px" in report  # the chosen element is outlined
    assert (tmp_path / "index.html").exists()


def qweb(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "trainers.cli.main", *args], capture_output=True, text=True, timeout=300)


def test_cli_train_resume_and_eval(tmp_path):
    run = str(tmp_path / "run")
    common = ("train", "--task", "click-test", "--out", run, "--seed", "1", "--set", "dqn.learning_starts=20",
              "--set", "dqn.eval_episodes=5", "--set", "dqn.checkpoint_interval=30")
    first = qweb(*common, "--steps", "40")
    assert first.returncode == 0, first.stderr
    again = qweb(*common, "--steps", "40")
    assert again.returncode == 2 and "--resume" in again.stderr  # never overwrites a run by accident
    changed = qweb("train", "--out", run, "--steps", "80", "--resume", "--set", "dqn.learning_rate=0.5")
    assert changed.returncode == 2 and "dqn.learning_rate = 0.001" in changed.stderr
    resumed = qweb("train", "--out", run, "--steps", "80", "--resume")  # the config comes from the checkpoint
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["global_step"] == 80
    assert summary["best_score"] is not None and "best.pt" in resumed.stdout
    best = qweb("eval", "--task", "click-test", "--policy", f"{run}/best.pt", "--episodes", "2", "--json")
    assert best.returncode == 0 and json.loads(best.stdout)["policy"].endswith("best.pt"), best.stderr
    ev = qweb("eval", "--task", "click-test", "--policy", f"{run}/checkpoint.pt", "--episodes", "3", "--json")
    assert ev.returncode == 0, ev.stderr
    result = json.loads(ev.stdout)
    assert result["policy"].endswith("checkpoint.pt") and len(result["per_episode"]) == 3


@pytest.fixture(scope="module")
def two_page_run(tmp_path_factory):
    """800 steps on enter-text with two pages stepped together; the folder kept at its first checkpoint."""
    out = tmp_path_factory.mktemp("enter-text-2")
    snap = out.parent / (out.name + "-snapshot")
    dqn = DQNConfig(eval_interval=400, eval_episodes=EVAL_EPISODES, checkpoint_interval=400, seed=0, num_envs=2)
    trainer = Trainer("enter-text", QWebConfig(), dqn, RewardConfig(), CurriculumConfig(), total_steps=800,
                      out_dir=out, progress=False)
    real_save = trainer.save

    def save_and_snapshot():
        real_save()
        if not snap.exists():
            shutil.copytree(out, snap)

    trainer.save = save_and_snapshot
    return trainer, trainer.run(), snap, dqn


def test_two_pages_learn_far_beyond_random(two_page_run):
    _, result, _, _ = two_page_run
    env = make_env("enter-text")
    try:
        random_rate = run_episodes(env, RandomPolicy(), EVAL_EPISODES, EVAL_SEED_BASE)["success_rate"]
    finally:
        env.close()
    assert result.global_step == 800 and result.eval["episodes"] == EVAL_EPISODES
    assert result.eval["success_rate"] >= random_rate + 0.5, (result.eval, random_rate)


def test_two_pages_resume_from_a_checkpoint_as_the_uninterrupted_run(two_page_run):
    full, _, snap, dqn = two_page_run
    counters = load_checkpoint(snap / "checkpoint.pt").counters
    assert 400 <= counters["global_step"] < 800
    resumed = Trainer("enter-text", QWebConfig(), dqn, RewardConfig(), CurriculumConfig(), total_steps=800,
                      out_dir=snap, resume=True, progress=False)
    assert (resumed.global_step, resumed.episodes, resumed.updates) == (
        counters["global_step"], counters["episodes"], counters["updates"])
    resumed.run()
    assert (resumed.global_step, resumed.episodes, resumed.updates) == (full.global_step, full.episodes, full.updates)
    for (name, a), b in zip(full.model.state_dict().items(), resumed.model.state_dict().values(), strict=True):
        assert torch.equal(a, b), name  # deterministic pages, checkpoint where no episode runs: the same run
