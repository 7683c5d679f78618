"""metrics.jsonl and its TensorBoard twin: the same values, trimmed alike on resume."""

from __future__ import annotations

import json

import pytest

from trainers.run.metrics import TENSORBOARD_DIR, MetricsWriter, read_metrics

event_accumulator = pytest.importorskip("tensorboard.backend.event_processing.event_accumulator")


def _scalars(folder, tag):
    acc = event_accumulator.EventAccumulator(str(folder))
    acc.Reload()
    return [(s.step, s.value) for s in acc.Scalars(tag)] if tag in acc.Tags()["scalars"] else []


def test_tensorboard_events_mirror_metrics_jsonl(tmp_path):
    w = MetricsWriter(tmp_path / "metrics.jsonl")
    for step in (100, 200, 300):
        w.write(step, {"rollout/success_rate": step / 1000, "curriculum/p": float("nan"), "flag": True, "name": "x"})
    w.close()
    assert [line["global_step"] for line in read_metrics(tmp_path / "metrics.jsonl")] == [100, 200, 300]
    got = _scalars(tmp_path / TENSORBOARD_DIR, "rollout/success_rate")
    assert [s for s, _ in got] == [100, 200, 300]
    assert [round(v, 6) for _, v in got] == [0.1, 0.2, 0.3]
    # NaN (null in the JSON), booleans and strings are not scalars.
    assert _scalars(tmp_path / TENSORBOARD_DIR, "curriculum/p") == []
    assert _scalars(tmp_path / TENSORBOARD_DIR, "flag") == []


def test_resume_drops_events_after_the_checkpoint_in_both(tmp_path):
    w = MetricsWriter(tmp_path / "metrics.jsonl")
    for step in (100, 200, 300, 400):  # killed after 400; the checkpoint was at 200
        w.write(step, {"losses/td_loss": float(step)})
    w.close()
    w = MetricsWriter(tmp_path / "metrics.jsonl", resume_step=200)
    for step in (300, 400):
        w.write(step, {"losses/td_loss": float(step) + 0.5})
    w.close()
    lines = read_metrics(tmp_path / "metrics.jsonl")
    assert [(line["global_step"], line["losses/td_loss"]) for line in lines] == [
        (100, 100.0), (200, 200.0), (300, 300.5), (400, 400.5)]
    assert _scalars(tmp_path / TENSORBOARD_DIR, "losses/td_loss") == [(100, 100.0), (200, 200.0), (300, 300.5), (400, 400.5)]


def test_no_event_files_when_switched_off(tmp_path):
    w = MetricsWriter(tmp_path / "metrics.jsonl", tensorboard=False)
    w.write(1, {"a": 1.0})
    w.close()
    assert not (tmp_path / TENSORBOARD_DIR).exists()
    assert json.loads((tmp_path / "metrics.jsonl").read_text())["a"] == 1.0
