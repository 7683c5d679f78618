"""The qweb command line, run as a user runs it (a subprocess, real browser)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.browser


def qweb(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "trainers.cli.main", *args], capture_output=True, text=True, timeout=300)


def test_tasks_json_lists_metadata():
    out = qweb("tasks", "--json")
    assert out.returncode == 0, out.stderr
    tasks = {t["name"]: t for t in json.loads(out.stdout)}
    assert tasks["book-flight-form"]["max_fields"] == 3
    assert {"max_steps", "instruction_space", "description", "success"} <= set(tasks["click-test"])


def test_eval_json_is_reproducible_and_complete():
    runs = [qweb("eval", "--task", "login-user", "--policy", "random", "--episodes", "5", "--seed", "7", "--json")
            for _ in range(2)]
    for r in runs:
        assert r.returncode == 0, r.stderr
    a, b = (json.loads(r.stdout) for r in runs)
    assert a["per_episode"] == b["per_episode"]
    assert [row["seed"] for row in a["per_episode"]] == [7, 8, 9, 10, 11]
    assert set(a) >= {"task", "policy", "episodes", "success_rate", "mean_reward", "mean_steps", "per_episode"}
    assert set(a["per_episode"][0]) == {"seed", "fields", "success", "reward", "steps", "step_limit", "browser_crash",
                                       "potential_start", "potential_max"}
    assert set(a["per_episode"][0]["fields"]) == {"username", "password"}


def test_eval_oracle_succeeds():
    r = qweb("eval", "--task", "enter-text", "--policy", "oracle", "--episodes", "3", "--json")
    result = json.loads(r.stdout)
    assert result["success_rate"] == 1.0
    assert all(row["potential_max"] == 1.0 and not row["step_limit"] for row in result["per_episode"])


def test_show_writes_a_screenshot(tmp_path):
    png = tmp_path / "shot.png"
    r = qweb("show", "--task", "click-button", "--seed", "1", "--screenshot", str(png))
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "args, message",
    [
        (("eval", "--task", "nope", "--episodes", "1"), "unknown task 'nope'"),
        (("train", "--task", "nope", "--steps", "10", "--out", "/tmp/qweb-never-written"), "unknown task 'nope'"),
        (("train-inet", "--task", "nope", "--steps", "10", "--out", "/tmp/qweb-never-written"), "unknown task 'nope'"),
        (("eval", "--task", "click-test", "--policy", "/no/such/file.pt"), "--policy must be"),
        (("train", "--task", "click-test", "--set", "curriculum.kind=warm-start", "--set", "curriculum.mix_share=1.5",
          "--steps", "10", "--out", "/tmp/qweb-never-written"), "curriculum mix_share must be within [0, 1], not 1.5"),
        (("train", "--task", "click-test", "--set", "curriculum.kind=warm-start", "--set", "curriculum.p_decay=geometric",
          "--set", "curriculum.final_p=0", "--steps", "10", "--out", "/tmp/qweb-never-written"),
         "curriculum final_p must be within (0, initial_p=0.85]"),
        (("train", "--preset", "no/such", "--out", "/tmp/qweb-never-written"), "no preset 'no/such'"),
        (("train", "--preset", "login-user/ar", "--set", "dqn.batchsize=3", "--out", "/tmp/qweb-never-written"),
         "--set dqn.batchsize=3: DQNConfig has no field 'batchsize'"),
        (("train", "--out", "/tmp/qweb-never-written"), "say what to train: --preset NAME"),
        (("train", "--task", "miniwob:click-button", "--set", "reward.augment=true", "--steps", "10", "--out",
          "/tmp/qweb-never-written"), "reward.augment: the miniwob:click-button page reports no potential"),
        (("train", "--task", "click-test", "--init-from", "/no/such.pt", "--steps", "10", "--out",
          "/tmp/qweb-never-written"), "--init-from: no checkpoint at /no/such.pt"),
    ],
)
def test_bad_input_gets_a_one_line_error(args, message):
    r = qweb(*args)
    assert r.returncode == 2
    assert message in r.stderr and r.stderr.count("\n") == 1


def test_corrupt_checkpoint_is_refused_in_one_line(tmp_path):
    bad = tmp_path / "checkpoint.pt"
    bad.write_bytes(b"\x00not a checkpoint at all")
    r = qweb("eval", "--task", "click-test", "--policy", str(bad), "--episodes", "1")
    assert r.returncode == 2 and r.stderr.startswith("qweb: error:") and r.stderr.count("\n") == 1
    assert bad.read_bytes() == b"\x00not a checkpoint at all"


def test_form_without_spec_is_refused():
    r = qweb("eval", "--form", "examples/forms/contact.html", "--episodes", "1")
    assert r.returncode == 2 and "--form and --spec go together" in r.stderr


def test_eval_warm_started_episodes_report_success_by_start():
    # p=1: the oracle has filled every field before the first step, so it only has to submit.
    r = qweb("eval", "--task", "login-user", "--policy", "oracle", "--warm-start-p", "1", "--episodes", "3", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert [row["potential_start"] for row in out["per_episode"]] == [1.0, 1.0, 1.0]
    assert out["mean_steps"] == 1 and out["success_rate"] == 1.0
    assert out["warm_start_p"] == 1.0 and out["success_by_start"] == {"1.000": {"episodes": 3, "success_rate": 1.0}}
    assert out["success_by_missing"] == {"none": {"episodes": 3, "success_rate": 1.0}}
    half = json.loads(qweb("eval", "--task", "login-user", "--policy", "random", "--warm-start-p", "0.5",
                           "--episodes", "12", "--json").stdout)
    for row in half["per_episode"]:  # what is missing is what the start lacked
        assert set(row["missing_start"]) <= {"username", "password"}
        assert row["potential_start"] == pytest.approx(1 - len(row["missing_start"]) / 2)
    assert len({tuple(r["missing_start"]) for r in half["per_episode"]}) > 1
    cold = json.loads(qweb("eval", "--task", "login-user", "--policy", "oracle", "--episodes", "3", "--json").stdout)
    assert [row["potential_start"] for row in cold["per_episode"]] == [0.0, 0.0, 0.0] and cold["mean_steps"] > 1
    assert "success_by_start" not in cold
    bad = qweb("eval", "--task", "login-user", "--warm-start-p", "1.5")
    assert bad.returncode == 2 and "--warm-start-p: must be within [0, 1], not 1.5" in bad.stderr


def test_eval_warm_start_is_refused_where_no_oracle_can_pre_solve():
    pytest.importorskip("miniwob")
    r = qweb("eval", "--task", "miniwob:click-button", "--policy", "random", "--warm-start-p", "0.5", "--episodes", "2")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "--warm-start-p needs goal items" in r.stderr and "miniwob:click-button has none" in r.stderr


@pytest.mark.parametrize("kind", ["warm-start", "goal-sim"])
def test_train_refuses_a_curriculum_where_the_oracle_has_nothing_to_solve(tmp_path, kind):
    # click-test's only goal item is its final click: every episode would be the plain task.
    out = tmp_path / "run"
    r = qweb("train", "--task", "click-test", "--set", f"curriculum.kind={kind}", "--steps", "10", "--out", str(out))
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert f"--curriculum {kind} needs goal items" in r.stderr and "click-test has none" in r.stderr
    assert not (out / "checkpoint.pt").exists()


def test_record_takes_a_form_and_its_spec_like_a_task(tmp_path):
    out = tmp_path / "rec"
    r = qweb("record", "--form", "examples/forms/contact.html", "--spec", "examples/forms/contact.json",
             "--policy", "oracle", "--episodes", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "recorded 2 episodes of oracle (2 successes)" in r.stdout
    folders = sorted(p for p in out.iterdir() if p.is_dir())
    assert len(folders) == 2 and all((f / "report.html").exists() and (f / "trace.jsonl").exists() for f in folders)
    assert (out / "index.html").exists()
    for args, message in ((("--form", "examples/forms/contact.html"), "--form and --spec go together"),
                          (("--form", "no/such.html", "--spec", "examples/forms/contact.json"), "no such file"),
                          ((), "say which task")):
        bad = tmp_path / "bad"
        r = qweb("record", *args, "--policy", "oracle", "--out", str(bad))
        assert r.returncode == 2 and message in r.stderr and r.stderr.count("\n") == 1, r.stderr
        assert not bad.exists()  # refused before the folder is made
