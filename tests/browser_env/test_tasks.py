"""The task registry and its metadata (no browser)."""

from __future__ import annotations

import json

import pytest

import browser_env
from browser_env.tasks import UnknownTaskError, load_spec

PAPER_TASKS = [
    "click-button", "click-collapsible", "click-dialog", "click-link", "click-tab", "enter-text-dynamic",
    "enter-password", "login-user", "navigate-tree", "enter-date", "choose-list", "click-pie", "social-media-all",
]


def test_every_paper_task_and_smoke_task_is_bundled():
    names = set(browser_env.bundled_tasks())
    missing = set(PAPER_TASKS + ["book-flight-form", "click-test", "enter-text"]) - names
    assert not missing, f"tasks missing: {sorted(missing)}"


def test_metadata_is_sane():
    for spec in browser_env.bundled_tasks().values():
        assert spec.max_steps >= 1 and spec.max_fields >= 1, spec.name
        assert spec.description and spec.success and spec.instruction, spec.name
        assert (spec.root / spec.page).is_file()


def test_book_flight_form_is_at_paper_scale():
    spec = browser_env.get_task("book-flight-form")
    assert spec.instruction_space >= 14_000_000
    assert spec.max_fields == 3


def test_unknown_task_lists_the_known_ones():
    with pytest.raises(UnknownTaskError) as err:
        browser_env.make_env("no-such-task")
    assert "click-test" in str(err.value) and "no-such-task" in str(err.value)


def test_ids_are_registered_without_launching_anything():
    import gymnasium

    spec = gymnasium.spec("qweb/click-test-v0")
    assert spec.entry_point == "browser_env.env:WebEnv"


def test_malformed_metadata_is_refused(tmp_path):
    (tmp_path / "x.json").write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        load_spec(tmp_path / "x.json", tmp_path)
    (tmp_path / "y.json").write_text(json.dumps({"name": "y"}))
    with pytest.raises(ValueError, match="lacks"):
        load_spec(tmp_path / "y.json", tmp_path)
