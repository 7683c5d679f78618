"""The element facts of browser_env/elements.py are the ones the page driver acts on."""

from __future__ import annotations

import json

import pytest
from playwright.sync_api import Error as PlaywrightError

from browser_env import ActionKind, WebAction
from browser_env.browser import DRIVER_JS, JS_DIR, build_driver_script, driver_script
from browser_env.elements import ELEMENT_ATTRIBUTES, TEXT_INPUT_TYPES, driver_constants, takes_text
from browser_env.env import WebEnv
from browser_env.forms import form_task
from browser_env.spaces import ELEMENT_FLAG_KEYS
from browser_env.static_dom import extract_static

STRUCTURE_KEYS = ("ref", "parent", "depth", "bbox")
# Every text-input type (upper case and no type at all among them), every other input type the
# driver can see (type=hidden is never visible), one the browser does not know, and the other
# controls and plain elements. No contenteditable region: the driver types into those, but an
# element dict cannot show one (see elements.takes_text).
INPUT_TYPES = sorted(TEXT_INPUT_TYPES - {"", "email"}) + [
    "EMAIL", "checkbox", "radio", "submit", "button", "reset", "range", "color", "file", "image", "no-such-type"]
PAGE = (
    "<!DOCTYPE html><html><head><meta charset='utf-8'></head><body>"
    + "<input id='plain'>"
    + "".join(f"<input id='i{n}' type='{t}'>" for n, t in enumerate(INPUT_TYPES))
    + "<textarea id='area-text'></textarea><select id='pick'><option>Ada</option><option>Bob</option></select>"
    + "<div id='box'>box</div><span>span</span><label for='plain'>label</label><a href='#x'>link</a>"
    + "<button id='send'>Send</button></body></html>"
)


@pytest.fixture
def form_env(tmp_path):
    (tmp_path / "types.html").write_text(PAGE)
    spec = {"submit": "#send", "max_steps": 200, "instructions": [{"fields": [["name", "Ada"]]}],
            "goal": [{"selector": "#plain", "check": "value", "field": "name"}]}
    (tmp_path / "types.json").write_text(json.dumps(spec))
    env = WebEnv(form_task(tmp_path / "types.html", tmp_path / "types.json"))
    yield env
    env.close()


def test_the_driver_is_loaded_with_the_python_facts():
    source = driver_script()
    assert source.count(json.dumps(driver_constants())) == 1
    assert "// @include" not in source and "QWEB_ELEMENTS" not in source
    parts = sorted(p.name for p in JS_DIR.glob("*.js") if f"// @include {p.name}" in DRIVER_JS.read_text())
    assert parts == ["actions.js", "extract.js", "navigation.js", "snapshot.js"]
    for part in parts:
        assert (JS_DIR / part).read_text() in source


@pytest.mark.browser
def test_element_dicts_carry_exactly_the_named_attributes(form_env):
    obs, _ = form_env.reset(seed=0)
    raw = form_env._call("extract", {"cap": 100})["elements"]
    static = extract_static(form_env.snapshot_html(), cap=100)["elements"]
    want = set(STRUCTURE_KEYS) | set(ELEMENT_ATTRIBUTES) | set(ELEMENT_FLAG_KEYS)
    assert len(raw) == len(static) == len(obs["elements"]) > 30
    for live, saved, seen in zip(raw, static, obs["elements"], strict=True):
        assert set(live) == set(saved) == set(seen) == want
        assert all(isinstance(live[k], str) for k in ELEMENT_ATTRIBUTES)
    assert [e["type"] for e in raw if e["tag"] == "input"] == [""] + INPUT_TYPES


@pytest.mark.browser
def test_the_driver_types_into_exactly_what_takes_text_accepts(form_env):
    obs, _ = form_env.reset(seed=0)
    accepted, refused = [], []
    for el in obs["elements"]:
        _, _, term, _, info = form_env.step(WebAction(ActionKind.TYPE, el["ref"], 0))
        assert not term
        (accepted if info["invalid_action"] is None else refused).append(el)
        if info["invalid_action"] is not None:
            assert "does not take text" in info["invalid_action"]
    named = {el["id"] for el in accepted}
    assert {"plain", "area-text", "pick", f"i{INPUT_TYPES.index('EMAIL')}"} <= named
    assert all(takes_text(el) for el in accepted)
    assert not any(takes_text(el) for el in refused)
    assert {el["type"] for el in refused} >= {"checkbox", "submit", "file", "no-such-type"}


@pytest.mark.browser
def test_the_driver_refuses_attributes_it_cannot_read(form_env):
    form_env.reset(seed=0)
    bare = form_env._session.context.browser.new_context()
    try:
        page = bare.new_page()
        page.evaluate(build_driver_script())  # the real facts load
        assert page.evaluate("() => typeof window.__qweb.call") == "function"
        extra = dict(driver_constants(), attributes=[*ELEMENT_ATTRIBUTES, "colour"])
        with pytest.raises(PlaywrightError, match='cannot read element attribute "colour"'):
            bare.new_page().evaluate(build_driver_script(extra))
        fewer = dict(driver_constants(), attributes=list(ELEMENT_ATTRIBUTES[:-1]))
        with pytest.raises(PlaywrightError, match="reads attributes browser_env/elements.py does not name"):
            bare.new_page().evaluate(build_driver_script(fewer))
    finally:
        bare.close()
