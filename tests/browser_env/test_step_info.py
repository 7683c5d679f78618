"""The env's info dicts: one record, the keys of each case and no others."""

from __future__ import annotations

import pytest

from browser_env.env import WebEnv
from browser_env.step_info import StepInfo

ALWAYS = ["success", "potential", "satisfied", "invalid_action", "elements_dropped", "steps"]
RESET = ALWAYS + ["instruction", "utterance", "goal", "seed"]


def _answer(done: bool, success: bool) -> dict:
    return {"status": {"done": done, "success": success, "potential": 0.5, "satisfied": [True, False]},
            "dom": {"dropped": 3}}


def test_a_step_reports_the_six_keys_and_success_only_when_done():
    info = StepInfo.from_answer(_answer(done=False, success=True), 2, None, step_limit=False).as_dict()
    assert list(info) == ALWAYS
    assert info == {"success": False, "potential": 0.5, "satisfied": [True, False], "invalid_action": None,
                    "elements_dropped": 3, "steps": 2}
    assert StepInfo.from_answer(_answer(done=True, success=True), 2, None).as_dict()["success"] is True


def test_optional_keys_appear_only_when_set():
    limit = StepInfo.from_answer(_answer(done=False, success=False), 5, "bad field", step_limit=True).as_dict()
    assert list(limit) == ALWAYS + ["step_limit"] and limit["step_limit"] is True and limit["invalid_action"] == "bad field"
    reset = StepInfo.from_answer(_answer(done=False, success=False), 0, None, instruction=[["k", "v"]],
                                 utterance="u", goal=[], seed=0).as_dict()
    assert list(reset) == RESET and reset["seed"] == 0  # a seed of 0 is a seed
    for why in ("navigated", "browser_crashed"):
        ended = StepInfo.without_answer(0.25, 4, **{why: "how"}).as_dict()
        assert ended == {"success": False, "potential": 0.25, "satisfied": [], "invalid_action": None,
                         "elements_dropped": 0, "steps": 4, why: "how"}


@pytest.mark.browser
def test_the_env_gives_each_case_its_keys():
    env = WebEnv("click-test", max_steps=2)
    try:
        _, info = env.reset(seed=3)
        assert list(info) == RESET and info["seed"] == 3 and info["steps"] == 0
        outside = {"element": env.element_cap - 1, "kind": 0, "field": 0}  # an invalid step changes nothing
        _, _, term, _, info = env.step(outside)
        assert not term and list(info) == ALWAYS and info["invalid_action"]
        _, _, term, _, info = env.step(outside)
        assert term and list(info) == ALWAYS + ["step_limit"] and info["steps"] == 2
    finally:
        env.close()
