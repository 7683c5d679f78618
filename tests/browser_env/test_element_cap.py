"""A goal element past the element cap: the oracle says so in one line, naming the option."""

from __future__ import annotations

import json

import pytest

from browser_env.env import WebEnv
from browser_env.forms import form_task
from trainers.evaluation.rollout import OraclePolicy, run_episodes

pytestmark = pytest.mark.browser


@pytest.fixture
def long_form(tmp_path):
    filler = "".join(f"<p>paragraph {i}</p>" for i in range(120))
    (tmp_path / "long.html").write_text(
        f"<!DOCTYPE html><html><head><meta charset='utf-8'></head><body>{filler}"
        "<input id='name' type='text'><button id='send'>Send</button></body></html>"
    )
    spec = {"submit": "#send", "instructions": [{"fields": [["name", "Ada"]]}],
            "goal": [{"selector": "#name", "check": "value", "field": "name"}]}
    (tmp_path / "long.json").write_text(json.dumps(spec))
    return tmp_path


def test_goal_beyond_the_element_cap_is_a_clear_error(long_form):
    env = WebEnv(form_task(long_form / "long.html", long_form / "long.json"))
    try:
        _, info = env.reset(seed=0)
        assert info["elements_dropped"] > 0
        says = r"input#name\) is outside the observed tree.*element_cap=100.*--element-cap"
        with pytest.raises(RuntimeError, match=says) as err:
            env.oracle_action()
        assert type(err.value).__name__ == "GoalOutsideTreeError"
    finally:
        env.close()
    env = WebEnv(form_task(long_form / "long.html", long_form / "long.json"), element_cap=200)
    try:
        assert run_episodes(env, OraclePolicy(), 2, seed=0)["success_rate"] == 1.0
    finally:
        env.close()
