"""benchmarks/run.py: the test block is read once per policy, and the README's table is that command's output."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def run_py():
    spec = importlib.util.spec_from_file_location("run_py", ROOT / "benchmarks" / "run.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def row(preset: str, rates: list[float], paper: str = "100") -> dict:
    per_seed = [{"seed": i, "test_success": r, "train_seconds": 10.0} for i, r in enumerate(rates)]
    return {"preset": preset, "task": preset.split("/")[0], "paper": paper, "per_seed": per_seed}


def test_the_test_block_is_evaluated_once_per_policy_and_again_for_a_new_one(run_py, tmp_path):
    policy = tmp_path / "best.pt"
    policy.write_bytes(b"weights one")
    calls = []

    def evaluate():
        calls.append(1)
        return {"success_rate": 0.5 * len(calls)}

    assert run_py.read_test_once(tmp_path, policy, evaluate, 100) == {"success_rate": 0.5}
    assert run_py.read_test_once(tmp_path, policy, evaluate, 100) == {"success_rate": 0.5}  # kept, not re-read
    assert len(calls) == 1
    policy.write_bytes(b"weights two")  # retrained: its test block is read afresh
    assert run_py.read_test_once(tmp_path, policy, evaluate, 100) == {"success_rate": 1.0}
    assert json.loads((tmp_path / "test.json").read_text())["policy_sha256"] != ""


def test_the_table_gives_mean_and_spread_and_says_when_a_row_has_fewer_than_three_seeds(run_py):
    rows = []
    for r in (row("a/qweb", [1.0, 0.9, 0.8]), row("b/qweb", [0.5], paper="26")):
        r["summary"] = run_py.summarise(r["per_seed"])
        rows.append(r)
    lines = run_py.table_lines(rows)
    assert "| `a/qweb` | a | 90.0 (80-100) | 3 | 100 |" in lines[2]
    assert "| `b/qweb` | b | 50.0 (50-50) | 1 seed so far | 26 |" in lines[3]
    assert "IQM" not in lines[0]  # no row has the 5 seeds an IQM needs


def test_the_readme_table_is_replaced_between_its_markers_and_nothing_else(run_py, tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{run_py.BEGIN}\nold table\n{run_py.END}\noutro\n")
    run_py.update_readme(readme, ["| new |"])
    assert readme.read_text() == f"intro\n{run_py.BEGIN}\n| new |\n{run_py.END}\noutro\n"
    text = (ROOT / "README.md").read_text()
    assert text.count(run_py.BEGIN) == 1 and text.count(run_py.END) == 1  # the real README has its markers
