"""benchmarks/time_to_success.py: a wall-clock limit on the old side, and the lower bound it reports."""

from __future__ import annotations

import json
import time
from pathlib import Path

from benchmark_scripts import load_benchmark

tts = load_benchmark("time_to_success")

# A stand-in for an old tree's `qweb train`: it logs two evaluations into its run folder and its first
# stage's, then trains "forever" (the limit must kill it, and its child, and come back).
SLOW_TRAIN = """
import json, subprocess, sys, time
from pathlib import Path
out = Path(sys.argv[sys.argv.index("--out") + 1])
(out / "init" / "base").mkdir(parents=True)
(out / "init" / "base" / "metrics.jsonl").write_text(
    json.dumps({"global_step": 2500, "eval/success_rate": 0.4, "time/wall_seconds": 60.0}) + "\\n")
(out / "metrics.jsonl").write_text(
    json.dumps({"global_step": 5000, "eval/success_rate": 0.7, "time/wall_seconds": 1.0}) + "\\n"
    + json.dumps({"global_step": 5100, "time/wall_seconds": 1.2}) + "\\n")
subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
time.sleep(600)
"""


def slow_tree(tmp_path: Path) -> Path:
    tree = tmp_path / "old"
    (tree / "trainers" / "cli").mkdir(parents=True)
    for pkg in ("trainers", "trainers/cli"):
        (tree / pkg / "__init__.py").write_text("")
    (tree / "trainers" / "cli" / "main.py").write_text(SLOW_TRAIN)
    return tree


def test_a_limited_old_seed_is_stopped_and_reads_what_it_reached(tmp_path):
    out = tmp_path / "runs" / "seed-0"
    start = time.monotonic()
    row = tts.run_seed(slow_tree(tmp_path), "some/preset", 0, out, 0.99, 100, limit=3.0)
    assert time.monotonic() - start < 30
    assert row["reached"] is None and row["stopped_after_seconds"] == 3.0
    assert row["best_validation"] == 0.7 and row["env_steps"] == 5100 and row["test_success"] is None
    # stopped for good: a rerun reads the same row and does not train again
    assert json.loads((out / "stopped.json").read_text()) == row
    assert tts.run_seed(tmp_path / "no-such-tree", "some/preset", 0, out, 0.99, 100, limit=3.0) == row


def test_a_stopped_old_side_makes_the_speed_up_a_lower_bound():
    old = tts.summarise([{"seed": 0, "reached": None, "stopped_after_seconds": 1800.0, "env_steps": 60000,
                          "best_validation": 0.3, "train_seconds": 1800.0, "test_success": None,
                          "test_episodes": []}])
    new = tts.summarise([{"seed": 0, "reached": {"step": 40000, "seconds": 600.0}, "env_steps": 45000,
                          "train_seconds": 700.0, "test_success": 1.0, "test_episodes": []}])
    assert old["stopped"] == 1 and old["mean_seconds_to_threshold"] is None and old["mean_test_success"] is None
    assert old["min_seconds_to_threshold"] == 1800.0 and new["min_seconds_to_threshold"] is None
    result = {"preset": "p", "threshold": 0.99, "episodes": 100, "machine": "m", "command": "c", "against": "abc",
              "trees": {"abc": {"summary": old, "per_seed": []}, "this tree": {"summary": new, "per_seed": []}},
              "ratio": {"to_threshold": None, "to_threshold_at_least": tts.ratio(1800.0, 600.0), "run": 2.57}}
    text = tts.table(result)
    assert "at least 3.0x to the threshold" in text and "no seed tested" in text
    assert "1 stopped by the limit first" in text


def test_the_index_sets_each_comparison_beside_its_ratio(tmp_path):
    side = {"summary": tts.summarise([{"seed": 0, "reached": {"step": 10, "seconds": 300.0}, "train_seconds": 400.0,
                                       "test_success": 1.0}]), "per_seed": [{}]}
    old = {"summary": tts.summarise([{"seed": 0, "reached": None, "stopped_after_seconds": 1800.0,
                                      "train_seconds": 1800.0, "test_success": None}]), "per_seed": [{}],
           "preset": "t/old"}
    (tmp_path / "t__new__vs_abc.json").write_text(json.dumps(
        {"preset": "t/new", "threshold": 0.99, "against": "abc", "trees": {"abc": old, "this tree": side},
         "ratio": {"to_threshold": None, "to_threshold_at_least": 6.0, "run": 4.5}}))
    (tmp_path / "plain.json").write_text(json.dumps({"preset": "p", "threshold": 1.0, "trees": {"this tree": side}}))
    tts.write_index(tmp_path)
    rows = [x for x in (tmp_path / "README.md").read_text().splitlines() if x.startswith("| [")]
    assert rows == ["| [t/new](t__new__vs_abc.md) | 99% | 1 | abc `t/old`: not within 1800 s | this tree `t/new`: 300 s, "
                    "test 100% | at least 6.0x | 4.5x |"]
