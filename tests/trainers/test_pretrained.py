"""The shipped policies (``trainers/pretrained/``): each listed file is there, small, intact, and acts."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from trainers.pretrained import FOLDER, index, resolve
from trainers.run.checkpoint import load_policy
from trainers.run.integrity import file_sha256

SHIPPED = sorted(index())


def test_the_index_lists_files_that_are_there_intact_and_small():
    for name, row in index().items():
        path = resolve(f"pretrained:{name}")
        assert path == FOLDER / row["file"] and file_sha256(path) == row["sha256"], name
        assert path.stat().st_size == row["bytes"] < 8_000_000, name  # a few MB each
        assert row["precision"] in ("half", "full") and row["preset"] and row["command"].startswith("python benchmarks/")
        loaded = load_policy(path)
        assert loaded.task == row["task"] and len(loaded.vocab) == row["words"]
    listed = subprocess.run([sys.executable, "-m", "trainers.cli.main", "pretrained", "--json"], capture_output=True,
                            text=True, timeout=120)
    assert listed.returncode == 0 and set(json.loads(listed.stdout)) == set(SHIPPED)


@pytest.mark.browser
@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_policy_runs_straight_after_setup(name):
    row = index()[name]
    r = subprocess.run([sys.executable, "-m", "trainers.cli.main", "eval", "--task", row["task"], "--policy",
                        f"pretrained:{name}", "--episodes", "10", "--seed", "1000000000", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["success_rate"] >= row["validation"][row["precision"]] - 0.3  # 10 validation pages
