"""User forms with a JSON spec run in the same sandboxed environment."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from browser_env.env import WebEnv
from browser_env.forms import FormSpecError, form_task, load_form_spec
from browser_env.session import PageScriptError
from trainers.rollout import OraclePolicy, RandomPolicy, run_episodes

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "forms"


@pytest.fixture
def form_dir(tmp_path):
    shutil.copy(EXAMPLES / "contact.html", tmp_path / "contact.html")
    shutil.copy(EXAMPLES / "contact.json", tmp_path / "contact.json")
    return tmp_path


@pytest.mark.browser
def test_oracle_fills_the_example_form_and_random_does_not(form_dir):
    env = WebEnv(form_task(form_dir / "contact.html", form_dir / "contact.json"))
    try:
        assert run_episodes(env, OraclePolicy(), 6, seed=0)["success_rate"] == 1.0
        assert run_episodes(env, RandomPolicy(), 10, seed=0)["success_rate"] < 0.5
        obs, info = env.reset(seed=2)
        assert {f["key"] for f in obs["fields"]} == {"name", "email"}
        # Submitting does not navigate (the form's action would leave the page).
        submit = next(i for i, e in enumerate(obs["elements"]) if e["id"] == "send")
        _, r, term, _, info = env.step({"element": submit, "kind": 0, "field": 0})
        assert term and r == -1.0 and "navigated" not in info
    finally:
        env.close()


@pytest.mark.browser
def test_selector_that_matches_nothing_is_a_clear_error(form_dir):
    spec = json.loads((form_dir / "contact.json").read_text())
    spec["goal"][0]["selector"] = "#no-such-input"
    (form_dir / "bad.json").write_text(json.dumps(spec))
    env = WebEnv(form_task(form_dir / "contact.html", form_dir / "bad.json"))
    try:
        with pytest.raises(PageScriptError, match="#no-such-input"):
            env.reset(seed=0)
    finally:
        env.close()


@pytest.mark.browser
def test_form_pages_cannot_read_outside_their_folder(form_dir):
    env = WebEnv(form_task(form_dir / "contact.html", form_dir / "contact.json"))
    try:
        env.reset(seed=0)
        got = env.page.evaluate("() => fetch('/form/../../etc/hostname').then(r => r.status).catch(() => 'blocked')")
        assert got == "blocked"
        got = env.page.evaluate("() => fetch('/form/contact.json').then(r => r.status).catch(() => 'blocked')")
        assert got == 200  # its own folder is served
    finally:
        env.close()


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda s: s.pop("submit"), "lacks submit"),
        (lambda s: s.update(instructions=[]), "non-empty list"),
        (lambda s: s["goal"][0].update(check="glows"), "needs a selector and a check"),
        (lambda s: s["goal"][0].update(field="age"), "is not a key"),
    ],
)
def test_malformed_specs_are_refused(form_dir, change, message):
    spec = json.loads((form_dir / "contact.json").read_text())
    change(spec)
    (form_dir / "bad.json").write_text(json.dumps(spec))
    with pytest.raises(FormSpecError, match=message):
        load_form_spec(form_dir / "bad.json")


def test_unreadable_or_invalid_spec(form_dir):
    (form_dir / "broken.json").write_text("{")
    with pytest.raises(FormSpecError, match="not valid JSON"):
        load_form_spec(form_dir / "broken.json")
    with pytest.raises(FormSpecError, match="cannot read"):
        load_form_spec(form_dir / "missing.json")
    with pytest.raises(FormSpecError, match="does not exist"):
        form_task(form_dir / "nope.html", form_dir / "contact.json")
