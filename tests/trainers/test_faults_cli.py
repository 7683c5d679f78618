"""qweb train killed with SIGKILL resumes; bad run folders are refused before training."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time

import pytest

from trainers.run.checkpoint import load_checkpoint

pytestmark = pytest.mark.browser
TRAIN = [sys.executable, "-m", "trainers.cli.main", "train", "--task", "click-test", "--no-progress",
         "--set", "dqn.checkpoint_interval=50", "--set", "dqn.eval_interval=100000", "--set", "dqn.learning_starts=20"]
RESUME_VERBOSE = [sys.executable, "-m", "trainers.cli.main", "-v", "train", "--no-progress"]
"""A resume takes every option from its checkpoint; ``-v`` logs the step it resumed at."""



def test_sigkill_at_a_random_moment_then_resume(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([*TRAIN, "--steps", "100000", "--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)
    try:
        while not (out / "checkpoint.pt").exists():
            assert proc.poll() is None, proc.stderr.read().decode()  # a run that died without a checkpoint
            time.sleep(0.2)
        time.sleep(random.uniform(0.5, 3.0))  # somewhere mid-run, maybe mid-write
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stderr.close()
    before = load_checkpoint(out / "checkpoint.pt")  # never half-written: it loads, digest and all
    steps_before = before.counters["global_step"]
    assert steps_before > 0
    target = steps_before + 200
    r = subprocess.run([*RESUME_VERBOSE, "--steps", str(target), "--out", str(out), "--resume"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    # The resume started where the kill left the checkpoint, not at zero and not at a later save.
    assert f"resumed {out} at step {steps_before}, episode {before.counters['episodes']}" in r.stderr, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["global_step"] == target
    steps = [json.loads(line)["global_step"] for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert steps == sorted(steps), "metrics.jsonl must continue, not restart"
    assert steps[-1] == target


@pytest.mark.parametrize("where", ["file", "nested-under-file"])
def test_unwritable_out_is_refused_before_training(tmp_path, where):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    out = blocker if where == "file" else blocker / "run"
    r = subprocess.run([*TRAIN, "--steps", "10", "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "qweb: error:" in r.stderr and "--out" in r.stderr
    assert blocker.read_text() == "x"  # nothing overwritten


def test_resume_without_a_run_is_refused(tmp_path):
    r = subprocess.run([*TRAIN, "--steps", "10", "--out", str(tmp_path / "none"), "--resume"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "holds no checkpoint.pt" in r.stderr


def _chromium_under(pid: int) -> list[int]:
    """Main Chromium processes (with our marker) descended from ``pid``."""
    from pathlib import Path

    parent, marked = {}, []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            stat = (proc / "stat").read_text()
            cmd = (proc / "cmdline").read_bytes()
        except OSError:
            continue
        parent[int(proc.name)] = int(stat.rsplit(")", 1)[1].split()[1])
        if b"--qweb-instance=" in cmd:
            marked.append(int(proc.name))
    def descends(p: int) -> bool:
        while p in parent and p > 1:
            if p == pid:
                return True
            p = parent[p]
        return False
    return [p for p in marked if descends(p)]


def test_browser_killed_during_training_is_relaunched_and_training_finishes(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([*TRAIN, "--steps", "400", "--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        while True:
            metrics = out / "metrics.jsonl"
            if metrics.exists() and any(json.loads(x)["global_step"] >= 100 for x in metrics.read_text().splitlines()):
                break
            assert proc.poll() is None  # a run that ended before step 100
            time.sleep(0.2)
        victims = _chromium_under(proc.pid)
        assert victims, "could not find the trainer's Chromium"
        os.kill(victims[0], signal.SIGKILL)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 0, err
    assert "relaunch" in err or "browser died" in err  # the env noticed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["global_step"] == 400
    steps = [json.loads(line)["global_step"] for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert steps == sorted(steps) and steps[-1] == 400  # counters intact, no restart


def test_a_second_run_into_a_running_runs_folder_is_refused_and_a_killed_runs_lock_is_taken_over(tmp_path):
    out = tmp_path / "run"
    # No periodic checkpoint: the kill below can never land inside a save.
    first = subprocess.Popen([*TRAIN, "--steps", "100000", "--set", "dqn.checkpoint_interval=0", "--set", "dqn.log_interval=10",
                              "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             start_new_session=True)
    try:
        while not (out / "metrics.jsonl").exists() or not (out / "metrics.jsonl").read_text():
            assert first.poll() is None, first.stderr.read().decode()  # a run that died before its first metrics
            time.sleep(0.2)
        for extra in ([], ["--overwrite"]):  # a new run there, or one replacing it: both would mix two runs
            r = subprocess.run([*TRAIN, "--steps", "10", "--out", str(out), *extra], capture_output=True, text=True,
                               timeout=120)
            assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
            assert f"in use by qweb process {first.pid}" in r.stderr
    finally:
        os.killpg(first.pid, signal.SIGKILL)
        first.wait()
        first.stderr.close()
    assert (out / ".qweb-run.lock").read_text().split() == [str(first.pid)]  # left behind by the killed run
    r = subprocess.run([*TRAIN, "--steps", "20", "--out", str(out), "--overwrite"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text())["global_step"] == 20


def test_overwrite_replaces_a_finished_run_and_keeps_the_users_files(tmp_path):
    out = tmp_path / "run"
    r = subprocess.run([*TRAIN, "--steps", "60", "--set", "dqn.eval_interval=30", "--set", "dqn.eval_episodes=2",
                        "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (out / "best.pt").exists()
    (out / "notes.txt").write_text("mine")
    r = subprocess.run([*TRAIN, "--steps", "20", "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--overwrite" in r.stderr
    r = subprocess.run([*TRAIN, "--steps", "20", "--out", str(out), "--overwrite"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert load_checkpoint(out / "checkpoint.pt").counters["global_step"] == 20  # the new run, from scratch
    assert load_checkpoint(out / "best.pt").counters["global_step"] == 20  # the old run's best.pt went with it
    steps = [json.loads(line)["global_step"] for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert max(steps) == 20  # its metrics too
    assert (out / "notes.txt").read_text() == "mine"
