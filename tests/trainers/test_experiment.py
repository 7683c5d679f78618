"""Run folders as the benchmark scripts use them: train, continue, evaluate, read (real browser)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from benchmark_scripts import load_benchmark

from browser_env import env_id
from trainers.evaluation.experiment import TrainingFailed, evaluate_greedy, read_run, train_run

pytestmark = pytest.mark.browser

SMALL = ["--task", "click-test", "--seed", "0", "--no-progress", "--embedding-dim", "8", "--hidden-dim", "16",
         "--learning-starts", "10", "--batch-size", "8", "--eval-interval", "0", "--eval-episodes", "3"]


def test_train_continue_evaluate_and_read(tmp_path):
    out = tmp_path / "run"
    train_run([*SMALL, "--steps", "30"], out)
    first = read_run(out)
    assert first.summary["global_step"] == 30 and first.wall_seconds > 0
    train_run([*SMALL, "--steps", "50"], out)  # the checkpoint is there: it resumes to 50
    log = read_run(out)
    assert log.summary["global_step"] == 50 and log.wall_seconds > first.wall_seconds
    assert set(log.time_share) >= {"env", "update"} and abs(sum(log.time_share.values()) - 1) < 0.01
    assert log.first_reaching(1.01) is None
    reached = log.first_reaching(0.0)
    assert reached is not None and reached["step"] == 30  # the first piece's final evaluation
    ev = evaluate_greedy(env_id("click-test"), out / "checkpoint.pt", 4, 10_000_000)
    assert ev["episodes"] == 4 and "per_episode" not in ev
    rows = evaluate_greedy(env_id("click-test"), out / "checkpoint.pt", 4, 10_000_000, per_episode=True)["per_episode"]
    assert [r["seed"] for r in rows] == list(range(10_000_000, 10_000_004))  # the episodes asked for, in order
    assert ev["success_rate"] == sum(r["success"] for r in rows) / 4  # the rate recounts from its rows
    traced = evaluate_greedy(env_id("click-test"), out / "checkpoint.pt", 4, 10_000_000, per_episode=True,
                             trace=True)["per_episode"]
    assert [r["success"] for r in traced] == [r["success"] for r in rows] and "actions" not in rows[0]
    for row in traced:  # one line per step, in words: click-test's only action is a click on an element
        assert len(row["actions"]) == row["steps"] and all(a.startswith("click <") for a in row["actions"]), row
    cli = subprocess.run([sys.executable, "-m", "trainers.cli.main", "eval", "--task", "click-test", "--policy",
                          str(out / "checkpoint.pt"), "--episodes", "4", "--seed", "10000000", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert cli.returncode == 0 and json.loads(cli.stdout)["success_rate"] == ev["success_rate"]  # qweb eval agrees
    # benchmarks/failures.py sorts the failed episodes of the same evaluation by how they failed
    script = Path(__file__).resolve().parents[2] / "benchmarks" / "failures.py"
    done = subprocess.run([sys.executable, str(script), "--policy", str(out / "checkpoint.pt"), "--task", "click-test",
                           "--name", "small", "--episodes", "4", "--out", str(tmp_path / "fail")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads((tmp_path / "fail" / "small.json").read_text())["analysis"]
    assert report["success_rate"] == ev["success_rate"] and report["failures"] == round(4 * (1 - ev["success_rate"]))
    assert sum(report["by_kind"].values()) == report["failures"] == len(report["failed"])
    shapes = report["by_value_shape"]  # click-test: one field, a button label in words
    assert sum(v["episodes"] for v in shapes.values()) == 4 and all(k.startswith("target: ") for k in shapes)
    for row in report["failed"]:
        assert row["step_limit"] == row["kind"].startswith(("every", "ran out"))
        assert len(row["actions"]) == row["steps"]  # what it did, for the reasons written from the report
    md = (tmp_path / "fail" / "small.md").read_text()
    assert "| how it failed |" in md
    assert all(f"- {row['seed']}: {'; '.join(row['actions'])}" in md for row in report["failed"])
    bad = subprocess.run([sys.executable, str(script), "--policy", str(tmp_path / "none.pt"), "--task", "click-test",
                          "--name", "x"], capture_output=True, text=True, timeout=60)
    assert bad.returncode != 0 and "no such file" in bad.stderr


def test_a_checkpoint_is_evaluated_on_the_pages_as_its_run_observed_them(tmp_path):
    out = tmp_path / "run"
    train_run([*SMALL, "--steps", "12", "--element-cap", "150"], out)  # official pages of 100-150 elements
    assert evaluate_greedy(env_id("click-test"), out / "checkpoint.pt", 1, 10_000_000)["element_cap"] == 150
    assert evaluate_greedy(env_id("click-test"), out / "checkpoint.pt", 1, 10_000_000, element_cap=40)["element_cap"] == 40
    for given, observed in (([], 150), (["--element-cap", "60"], 60)):
        cli = subprocess.run([sys.executable, "-m", "trainers.cli.main", "eval", "--task", "click-test", "--policy",
                              str(out / "checkpoint.pt"), "--episodes", "1", "--json", *given],
                             capture_output=True, text=True, timeout=300)
        assert cli.returncode == 0 and json.loads(cli.stdout)["element_cap"] == observed, cli.stderr


def test_a_run_reading_nearby_labels_is_trained_resumed_and_evaluated_so(tmp_path):
    out = tmp_path / "run"
    train_run([*SMALL, "--steps", "12", "--set", 'run.label_names="nearby"'], out)
    train_run([*SMALL, "--steps", "20"], out)  # resumes from its own config
    run = json.loads((out / "summary.json").read_text())
    assert run["global_step"] == 20
    assert evaluate_greedy(env_id("click-test"), out / "checkpoint.pt", 1, 10_000_000)["label_names"] == "nearby"
    cli = subprocess.run([sys.executable, "-m", "trainers.cli.main", "eval", "--task", "click-test", "--policy",
                          str(out / "checkpoint.pt"), "--episodes", "1", "--json"], capture_output=True, text=True, timeout=300)
    assert cli.returncode == 0 and json.loads(cli.stdout)["label_names"] == "nearby", cli.stderr
    plain = tmp_path / "plain"
    train_run([*SMALL, "--steps", "12"], plain)  # the task's own: a bundled page reads aria-label or title only
    assert evaluate_greedy(env_id("click-test"), plain / "checkpoint.pt", 1, 10_000_000)["label_names"] == "off"
    # The form filler's benchmark runs the hand-written forms as the run observed its pages too.
    import browser_env.env

    seen = []

    class Recorded(browser_env.env.WebEnv):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            seen.append(self.label_names)

    form_filler = load_benchmark("form_filler")
    page = Path(__file__).resolve().parents[2] / "examples" / "forms" / "member-login.html"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(browser_env.env, "WebEnv", Recorded)
        assert form_filler.evaluate_form(page, page.with_suffix(".json"), out / "checkpoint.pt", 1)["episodes"] == 1
    assert seen == ["nearby"]



def test_a_failing_run_raises(tmp_path):
    with pytest.raises(TrainingFailed):
        train_run(["--task", "no-such-task", "--steps", "10", "--no-progress"], tmp_path / "run")
    with pytest.raises(FileNotFoundError):
        read_run(tmp_path / "run")
