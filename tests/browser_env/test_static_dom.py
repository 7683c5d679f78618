"""Static extraction from saved HTML agrees with the live extractor."""

from __future__ import annotations

import pytest

import browser_env
from browser_env.static_dom import extract_static

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("task", sorted(browser_env.bundled_tasks()))
def test_live_and_static_extraction_agree_on_first_page(task):
    env = browser_env.make_env(task).unwrapped
    try:
        obs, _ = env.reset(seed=11)
        live = env._call("extract", {"cap": 100})
        static = extract_static(env.snapshot_html(), cap=100)
    finally:
        env.close()
    assert len(live["elements"]) == len(static["elements"]) > 0
    for a, b in zip(live["elements"], static["elements"], strict=True):
        assert b["bbox"] == pytest.approx(a["bbox"], abs=0.01)
        a, b = dict(a, bbox=None), dict(b, bbox=None)
        assert a == b


def test_plain_html_without_live_state():
    html = """<html><body><div id="area"><p>Hello <b>big</b> world</p>
    <input id="a" value="v"><div style="display: none"><button>gone</button></div>
    <select name="s"><option value="1">one</option><option value="2" selected>two</option></select></div></body></html>"""
    tree = extract_static(html)
    tags = [e["tag"] for e in tree["elements"]]
    assert tags == ["div", "p", "b", "input", "select", "option", "option"]
    assert tree["hidden"] == 1
    p = tree["elements"][1]
    assert p["text"] == "Hello world" and not p["leaf"]
    assert tree["elements"][3]["value"] == "v" and tree["elements"][4]["value"] == "2"


def test_a_script_built_select_shows_its_options_as_separate_words():
    # A page that builds <option>s in script leaves no space between them, and textContent ran
    # "Uruguay" and "Burkina Faso" together into "UruguayBurkina Faso": no word of the instruction.
    pytest.importorskip("miniwob")
    env = browser_env.make_env("miniwob:choose-list").unwrapped
    try:
        obs, _ = env.reset(seed=3)
        target = dict((f["key"], f["value"]) for f in obs["fields"])["target"]
        static = extract_static(env.snapshot_html(), cap=100)
        options = env.page.evaluate("() => [...document.querySelectorAll('#options option')].map(o => o.textContent)")
    finally:
        env.close()
    select = next(e for e in obs["elements"] if e["tag"] == "select")
    assert select["leaf"] and select["text"] == " ".join(options) and target in options and len(options) > 2
    assert next(e for e in static["elements"] if e["tag"] == "select")["text"] == select["text"]
