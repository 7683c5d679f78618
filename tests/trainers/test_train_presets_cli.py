"""qweb train from a preset: one command, and stopping plus --resume equals the uninterrupted run."""

from __future__ import annotations

import subprocess
import sys

import pytest
import torch

from trainers.run.checkpoint import load_checkpoint
from trainers.run.metrics import read_metrics

pytestmark = pytest.mark.browser
# One page: a preset at book-flight's pace (dqn.num_envs 4) resumed after a cut ends with other
# episode counters than the uninterrupted run (a known gap of several pages, docs/usage.md).
SMALL = ("--set", "dqn.num_envs=1", "--set", "dqn.train_freq=1",
         "--set", "dqn.eval_interval=0", "--set", "dqn.checkpoint_interval=100", "--set", "dqn.learning_starts=50",
         "--set", "model.embedding_dim=8", "--set", "model.hidden_dim=16", "--no-progress")


def qweb(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "trainers.cli.main", *args], capture_output=True, text=True, timeout=600)


def test_a_preset_stopped_and_resumed_with_no_other_flag_is_the_uninterrupted_run(tmp_path):
    cut, whole = tmp_path / "cut", tmp_path / "whole"
    r = qweb("train", "--preset", "click-button/qweb", "--steps", "300", "--out", str(cut), *SMALL)
    assert r.returncode == 0, r.stderr
    r = qweb("train", "--out", str(cut), "--resume", "--steps", "600", "--no-progress")
    assert r.returncode == 0, r.stderr
    r = qweb("train", "--preset", "click-button/qweb", "--steps", "600", "--out", str(whole), *SMALL)
    assert r.returncode == 0, r.stderr
    a, b = load_checkpoint(cut / "checkpoint.pt"), load_checkpoint(whole / "checkpoint.pt")
    assert a.counters == b.counters and a.counters["global_step"] == 600
    assert a.configs == b.configs and a.configs["dqn"]["exploration_steps"] == 3000  # the preset's, absolute
    assert a.extra["run"]["preset"] == "click-button/qweb" and a.extra["run"]["steps"] == 600
    for (name, x), y in zip(a.model.items(), b.model.values(), strict=True):
        assert torch.equal(x, y), name
    # The same lines, but for the evaluation every run piece ends with (the cut one's at step 300).
    def strip(lines):
        return [{k: v for k, v in m.items() if not k.startswith("time/")} for m in lines
                if not (m["global_step"] == 300 and "eval/success_rate" in m)]

    assert strip(read_metrics(cut / "metrics.jsonl")) == strip(read_metrics(whole / "metrics.jsonl"))


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("small") / "run"
    r = qweb("train", "--task", "click-test", "--steps", "60", "--out", str(out), *SMALL)
    assert r.returncode == 0, r.stderr
    return out


@pytest.mark.parametrize(("args", "message"), [
    (("--set", "dqn.batch_size=64"), "the run to resume has dqn.batch_size = 32"),
    (("--seed", "3"), "--seed 3: the run to resume has 0"),
    (("--preset", "login-user/ar"), "--preset login-user/ar: the run to resume has None"),
    (("--task", "click-button"), "--task click-button: the run to resume has 'click-test'"),
    (("--steps", "50"), "--steps 50: the run is already at step 60"),
])
def test_resume_refuses_anything_but_more_steps_by_name(small_run, args, message):
    out = small_run
    r = qweb("train", "--out", str(out), "--resume", *args)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert message in r.stderr
    assert load_checkpoint(out / "checkpoint.pt").counters["global_step"] == 60  # nothing changed


def test_a_preset_continued_from_another_presets_run_trains_that_one_first_in_its_own_folder(tmp_path, monkeypatch):
    """``run.init_from = "preset:NAME"``: one command trains NAME, then this preset from its weights."""
    from trainers import presets
    from trainers.cli.main import main

    root = tmp_path / "presets"
    (root / "chain").mkdir(parents=True)
    small = ('[model]\nembedding_dim = 8\nhidden_dim = 16\n[dqn]\neval_interval = 0\ncheckpoint_interval = 0\n'
             'learning_starts = 20\nexploration_steps = 30\n')
    (root / "chain" / "first.toml").write_text('version = 1\n[run]\ntask = "click-test"\nsteps = 40\n' + small)
    (root / "chain" / "second.toml").write_text(
        'version = 1\n[run]\ntask = "click-test"\nsteps = 70\ninit_from = "preset:chain/first"\n' + small)
    monkeypatch.setattr(presets, "PRESET_ROOT", root)
    out = tmp_path / "run"
    assert main(["train", "--preset", "chain/second", "--out", str(out), "--no-progress"]) == 0
    stage = out / "init" / "chain__first" / "checkpoint.pt"
    first, second = load_checkpoint(stage), load_checkpoint(out / "checkpoint.pt")
    assert first.counters["global_step"] == 40 and first.extra["run"]["preset"] == "chain/first"
    assert second.counters["global_step"] == 70 and second.extra["init_from"] == str(stage)
    assert set(first.vocab["words"]) <= set(second.vocab["words"])  # it grew from the first run's vocabulary
    # Resuming continues the second run alone; the finished first one is read, never trained again.
    before = stage.stat().st_mtime_ns
    assert main(["train", "--out", str(out), "--resume", "--steps", "90", "--no-progress"]) == 0
    assert load_checkpoint(out / "checkpoint.pt").counters["global_step"] == 90
    assert stage.stat().st_mtime_ns == before and load_checkpoint(stage).counters["global_step"] == 40
