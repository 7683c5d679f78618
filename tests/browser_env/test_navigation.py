"""Pages that navigate from script: the step ends as a failure and every later reset works."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from browser_env import ActionKind, WebAction
from browser_env.env import WebEnv
from browser_env.forms import form_task
from browser_env.session import PageScriptError
from trainers.evaluation.rollout import OraclePolicy, run_episodes

pytestmark = pytest.mark.browser

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "forms"
# The buttons of pages/navigates.html, each navigating its own way.
KINDS = ["assign", "submit", "refresh", "blank", "back", "reload", "sneaky"]


@pytest.mark.parametrize("kind", KINDS)
def test_script_navigation_ends_the_episode_and_every_reset_after_works(make_fixture_env, kind):
    env = make_fixture_env("navigates.html", call_timeout=10)
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        ref = next(e["ref"] for e in obs["elements"] if e["id"] == kind)
        _, r, term, trunc, info = env.step(WebAction(ActionKind.CLICK, ref))
        if not term:  # a meta refresh fires after the step that inserted it: the next step sees it
            assert kind == "refresh" and r == -0.1
            _, r, term, trunc, info = env.step(WebAction(ActionKind.CLICK, ref))
        assert term and not trunc and r == -1.0 and not info["success"] and info["navigated"], (seed, info)
        assert len(env._session.context.pages) == 1
    result = run_episodes(env, OraclePolicy(), 2, seed=10)
    assert result["success_rate"] == 1.0
    assert env.page.url.endswith("/navigates.html")


@pytest.mark.parametrize("kind", ["script", "refresh", "onload"])
def test_page_that_navigates_while_loading_is_a_clear_error(make_fixture_env, kind):
    env = make_fixture_env(f"navigates-at-load-{kind}.html", call_timeout=10)
    for seed in range(3):  # the same error every time, not a different one from a half-loaded page
        with pytest.raises(PageScriptError, match="the page navigated by itself while loading"):
            env.reset(seed=seed)


def _form(tmp_path: Path, head: str = "", button: str = "") -> WebEnv:
    """The example contact form with extra markup in its head (and on its send button)."""
    html = (EXAMPLES / "contact.html").read_text()
    assert "</head>" in html and 'id="send"' in html
    html = html.replace("</head>", head + "</head>", 1).replace('id="send"', 'id="send" ' + button, 1)
    (tmp_path / "contact.html").write_text(html)
    (tmp_path / "elsewhere.html").write_text("<!DOCTYPE html><p>somewhere else</p>")
    shutil.copy(EXAMPLES / "contact.json", tmp_path / "contact.json")
    return WebEnv(form_task(tmp_path / "contact.html", tmp_path / "contact.json"), call_timeout=10)


@pytest.mark.parametrize("head", ["<script>location.href = 'elsewhere.html';</script>",
                                  '<meta http-equiv="refresh" content="0; url=elsewhere.html">'])
def test_form_that_navigates_while_loading_says_so(tmp_path, head):
    # It used to fail with "selector matches nothing": the spec's selectors ran on elsewhere.html.
    env = _form(tmp_path, head=head)
    try:
        for seed in range(2):
            with pytest.raises(PageScriptError, match="navigated by itself while loading") as err:
                env.reset(seed=seed)
            assert "matches nothing" not in str(err.value)
    finally:
        env.close()


def test_form_whose_send_button_calls_form_submit_keeps_the_task_verdict(tmp_path):
    # The task's submit element ends the episode; its handler's form.submit() navigates nowhere.
    env = _form(tmp_path, button="onclick=\"this.form.submit()\"")
    try:
        result = run_episodes(env, OraclePolicy(), 4, seed=0)
        assert result["success_rate"] == 1.0 and result["mean_reward"] > 0
        assert env.page.url.endswith("/contact.html")
    finally:
        env.close()
