"""The agent reads the element facts of browser_env.elements, not copies of them."""

from __future__ import annotations

from qweb_obs import element, login_form

import agent.encoding
import browser_env.elements
from browser_env.spaces import observation_space


def test_the_agent_names_are_browser_envs():
    assert agent.encoding.ATTRIBUTES is browser_env.elements.ELEMENT_ATTRIBUTES
    assert agent.encoding.TEXT_INPUT_TYPES is browser_env.elements.TEXT_INPUT_TYPES
    assert agent.encoding.takes_text is browser_env.elements.takes_text


def test_hand_made_observations_are_observations():
    # The agent tests' element dicts carry exactly the observation's keys (a new attribute
    # in browser_env.elements must reach them too).
    assert observation_space(100).contains(login_form())
    assert set(element(0)) == set(observation_space(100)["elements"].feature_space.spaces)


def test_takes_text_reads_tag_and_type():
    assert agent.encoding.takes_text({"tag": "input", "type": "Email"})
    assert agent.encoding.takes_text({"tag": "input", "type": ""}) and agent.encoding.takes_text({"tag": "select"})
    assert not agent.encoding.takes_text({"tag": "input", "type": "checkbox"})
    assert not agent.encoding.takes_text({"tag": "div", "type": "text"})
