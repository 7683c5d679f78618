"""benchmarks/run.py: the test block is read once per policy, and the README's table is that command's output."""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

import pytest
from benchmark_scripts import load_benchmark

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def run_py():
    return load_benchmark("run", "run_py")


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


def test_the_table_reads_a_preset_edited_since_with_a_key_this_code_lacks_or_removed(run_py, monkeypatch):
    import trainers.presets as presets

    edited = {"version": 3, "paper": "77", "run": {"task": "a"}, "dqn": {"a_key_from_the_future": 1}}
    read = presets._read
    monkeypatch.setattr(presets, "_read", lambda name: edited if name == "a/new" else read(name))
    with pytest.raises(presets.PresetError):
        presets.load_preset("a/new")  # what the table used to call: the rewrite failed at the end of a run
    rows = [{**row("a/new", [1.0], paper=""), "version": 2}, {**row("gone/qweb", [0.5], paper=""), "version": 1}]
    for r in rows:
        r["summary"] = run_py.summarise(r["per_seed"])
    lines = run_py.table_lines(rows)
    assert lines[2].startswith("| `a/new` (version 2; the file is now 3) | a | 100.0 (100-100) | 1 seed so far | 77 |")
    assert lines[3].startswith("| `gone/qweb` | gone | 50.0 (50-50) | 1 seed so far |  |")


def test_the_readme_table_is_replaced_between_its_markers_and_nothing_else(run_py, tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{run_py.BEGIN}\nold table\n{run_py.END}\noutro\n")
    run_py.update_readme(readme, ["| new |"])
    assert readme.read_text() == f"intro\n{run_py.BEGIN}\n| new |\n{run_py.END}\noutro\n"
    text = (ROOT / "README.md").read_text()
    assert text.count(run_py.BEGIN) == 1 and text.count(run_py.END) == 1  # the real README has its markers


@pytest.fixture(scope="module")
def suite_py():
    return load_benchmark("official_suite")


def test_the_official_table_sets_each_task_beside_the_published_figures_and_means_the_shared_ones(suite_py):
    rows = [{"task": "click-button", "preset": "miniwob/click-button/qweb", "version": 2, "sets": [],
             "summary": {"mean": 0.9, "min": 0.8, "max": 1.0, "seeds": 3},
             "per_seed": [{"train_seconds": 30.0}, {"train_seconds": 40.0}, {"train_seconds": 50.0}]},
            {"task": "book-flight", "preset": "miniwob/qweb", "sets": ['run.task="miniwob:book-flight"'],
             "summary": {"mean": 0.5, "min": 0.5, "max": 0.5, "seeds": 1}}]
    lines = suite_py.table(rows)
    flight = "book-flight †" if importlib.util.find_spec("miniwob") else "book-flight"  # its datepicker keeps state
    assert lines[2].startswith(f"| {flight} | 50.0 (50-50) | 1 seed so far |")
    assert lines[2].endswith("|  |  | 87 | 87 |  |")  # CC-Net 0.87 and human 0.87; neither paper reports it
    assert lines[3] == "| click-button | 90.0 (80-100) | 3 | `miniwob/click-button/qweb` v2 | 100 | 100 | 100 | 98 | 40 |"
    assert lines[4] == "| mean over the 1 tasks every column reports | 90.0 | | | 100.0 | 100.0 | 100.0 | 98.0 | |"
    assert lines[5] == "| mean over the 2 tasks CC-Net reports | 70.0 | | | | | 93.5 | | |"  # book-flight too
    assert (lines[7].startswith("† Declared nondeterministic") if importlib.util.find_spec("miniwob") else len(lines) == 6)
    assert {suite_py.paper_preset(t) for t in suite_py.PAPER_TASKS} <= set(suite_py.list_presets())


def _checkpoint_of(folder: Path, version: int, step: int, steps: int, stopped_at: int | None = None) -> None:
    from trainers.run.checkpoint import Checkpoint, save_checkpoint

    folder.mkdir(parents=True)
    extra = {"run": {"preset": "click-button/qweb", "preset_version": version, "steps": steps},
             "stop_rule": {"streak": 2 if stopped_at else 0, "stopped_at": stopped_at}}
    save_checkpoint(folder / "checkpoint.pt", Checkpoint(task="click-button", model={}, target={}, optimizer={}, vocab={},
                                                         configs={}, counters={"global_step": step}, extra=extra))


def test_a_seed_trained_by_another_preset_version_is_refused_and_a_finished_one_is_kept(run_py, tmp_path):
    _checkpoint_of(tmp_path / "old", version=1, step=10000, steps=10000)
    with pytest.raises(SystemExit, match="trained by version 1 of click-button/qweb, which is now version 2"):
        run_py.train_seed_run("click-button/qweb", 0, tmp_path / "old", [], 2)
    _checkpoint_of(tmp_path / "stopped", version=2, step=1500, steps=10000, stopped_at=1500)
    run_py.train_seed_run("click-button/qweb", 0, tmp_path / "stopped", [], 2)  # ended by its stop rule: not resumed
    assert sorted(p.name for p in (tmp_path / "stopped").iterdir()) == ["checkpoint.pt"]


def test_the_general_sweep_is_every_official_task_but_those_left_out_with_a_reason(suite_py):
    pytest.importorskip("miniwob")
    from browser_env.official import official_tasks

    sweep = suite_py.sweep_tasks()
    left_out = suite_py.SWEEP["excluded"]
    registered = {t.removeprefix("miniwob:") for t in official_tasks()}
    assert set(sweep) | set(left_out) == registered and not set(sweep) & set(left_out)
    assert set(left_out.values()) <= set(suite_py.SWEEP["reasons"])  # every one of them has a stated reason
    assert set(suite_py.PAPER_TASKS) <= set(sweep)  # the paper's thirteen are clicks and typing
    assert {"drag-box", "draw-line", "copy-paste"} <= set(left_out)


def test_the_readme_carries_the_official_short_table_between_its_own_markers(suite_py, tmp_path):
    rows = [{"task": "click-dialog", "summary": {"mean": 1.0, "min": 1.0, "max": 1.0, "seeds": 3}}]
    assert suite_py.short_table(rows)[2] == "| miniwob:click-dialog | 100.0 (100-100) | 3 | 100 | 100 |"
    text = (ROOT / "README.md").read_text()
    assert text.count(suite_py.BEGIN) == 1 and text.count(suite_py.END) == 1
    readme = tmp_path / "README.md"
    readme.write_text(f"a\n{suite_py.BEGIN}\nold\n{suite_py.END}\nb\n")
    suite_py.update_readme(readme, ["| new |"], suite_py.BEGIN, suite_py.END)
    assert readme.read_text() == f"a\n{suite_py.BEGIN}\n| new |\n{suite_py.END}\nb\n"


def test_the_sweep_table_names_every_task_without_a_row_and_why(suite_py):
    pytest.importorskip("miniwob")
    sweep = suite_py.sweep_tasks()
    beyond = suite_py.SWEEP["beyond_general"]
    assert set(beyond) <= set(sweep)  # in the sweep: clicks and typing, only the general preset cannot take them
    rows = [{"task": task} for task in sweep if task not in beyond][:-2]
    lines = suite_py.without_row(rows)
    assert lines[1] == f"Sweep tasks without a row ({len(beyond) + 2} of {len(sweep)}):"
    assert any(line.startswith("- click-checkboxes-large: not run, it names 8 to 13 boxes") for line in lines)
    assert lines[-1].startswith("- not yet run (2): ")
    assert suite_py.without_row([{"task": task} for task in sweep]) == []


def test_every_row_below_the_paper_or_cc_net_gives_its_reason_or_says_it_has_none(suite_py, tmp_path):
    def summary(mean):
        return {"mean": mean, "min": mean, "max": mean, "seeds": 1}

    rows = [{"task": "click-button", "version": 5, "summary": summary(1.0)},  # at the paper and CC-Net: no line
            {"task": "click-link", "version": 5, "summary": summary(0.99)},  # CC-Net 99, the paper 100
            {"task": "choose-list", "version": 5, "summary": summary(0.5)},
            {"task": "email-inbox", "version": 5, "summary": summary(0.9)}]
    why = {"choose-list": {"version": 5, "why": "It clicks the wrong option.", "reports": ["results/failures/x.md"]},
           "email-inbox": {"version": 4, "why": "Forwarding.", "reports": ["results/failures/y.md"]}}
    out = suite_py.ROOT / "results" / "official" / "general"
    lines = suite_py.below_published(rows, why, out)
    assert lines[2:] == [
        "- **choose-list** 50.0 (CC-Net 99): It clicks the wrong option. [analysis](../../failures/x.md)",
        "- **click-link** 99.0 (QWeb paper 100): no failure analysis yet.",
        "- **email-inbox** 90.0 (CC-Net 100): Forwarding. [analysis](../../failures/y.md) "
        "(the analysis is of version 4; the row is version 5)"]
    assert suite_py.below_published(rows[:1], why, out) == []


def test_the_official_tables_reasons_name_analyses_that_exist(suite_py):
    for table in ("general", "paper"):
        path = suite_py.ROOT / "results" / "official" / table / suite_py.WHY
        for task, entry in json.loads(path.read_text()).items() if path.exists() else ():
            assert entry["why"] and entry["reports"], task
            assert all((suite_py.ROOT / r).exists() for r in entry["reports"]), task


def test_the_official_tables_link_only_files_of_this_repository(suite_py):
    # A table rewritten by a copy of the repository elsewhere (a worktree) once linked its analyses there.
    for table in ("general", "paper"):
        folder = suite_py.ROOT / "results" / "official" / table
        for link in re.findall(r"\]\(([^)#]+)\)", (folder / "README.md").read_text()):
            if "://" not in link:
                target = (folder / link).resolve()
                assert target.is_relative_to(suite_py.ROOT) and target.exists(), link
