"""Static extraction from saved HTML agrees with the live extractor."""

from __future__ import annotations

import pytest

import browser_env
from browser_env.env import WebEnv
from browser_env.forms import form_task
from browser_env.static_dom import extract_static

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("task", sorted(browser_env.bundled_tasks()))
def test_live_and_static_extraction_agree_on_first_page(task):
    env = browser_env.make_env(task).unwrapped
    try:
        obs, _ = env.reset(seed=11)
        live = env._call("extract", {"cap": 100, "label_names": env.task.label_names})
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


# Every way a page names a box, and what a screen reader reads out for each.
NAMED = """<html><body><div id="area">
<label for="u">User <b>name</b></label><input id="u">
<label>Country <select id="c"><option>France</option><option>Peru</option></select></label>
<span id="n1">Card</span><span id="n2">number</span><input id="cc" aria-labelledby="n1 n2" aria-label="ignored">
<input id="a" aria-label="Promo code" title="not this">
<input id="t" title="Search the site">
<label for="p">Password</label><label for="p">(6+ letters)</label><input id="p" type="password">
<span>Phone</span><input id="ph">
<input type="checkbox" id="k"><label for="k">Remember me</label>
</div></body></html>"""
NAMES = {"u": "User name", "c": "Country", "cc": "Card number", "a": "Promo code", "t": "Search the site",
         "p": "Password (6+ letters)", "ph": "", "k": "Remember me"}


def test_plain_html_gives_each_box_the_name_a_screen_reader_reads():
    by_id = {e["id"]: e["aria_label"] for e in extract_static(NAMED, label_names=True)["elements"] if e["id"]}
    assert {k: by_id[k] for k in NAMES} == NAMES
    plain = {e["id"]: e["aria_label"] for e in extract_static(NAMED)["elements"] if e["id"]}
    assert plain["u"] == plain["c"] == plain["p"] == "" and plain["a"] == "Promo code" and plain["cc"] == "ignored"


def test_a_form_page_observes_the_same_names_live_as_static_and_a_page_script_cannot_change_them(tmp_path):
    page = tmp_path / "named.html"
    # The page replaces the getters the driver reads labels with, and the label's text node.
    page.write_text(NAMED.replace("</div></body>", """</div><script>
      for (const C of [HTMLInputElement, HTMLSelectElement])
        Object.defineProperty(C.prototype, 'labels', { get() { return []; } });
      Element.prototype.getAttribute = function () { return 'forged'; };
    </script></body>"""))
    spec = tmp_path / "named.json"
    spec.write_text('{"name": "named", "submit": "#k", "instructions": [{"fields": [["user", "ada"]]}], '
                    '"goal": [{"selector": "#u", "check": "value", "field": "user"}]}')
    env = WebEnv(form_task(page, spec))
    try:
        obs, _ = env.reset(seed=0)
        snapshot = env.snapshot_html()
    finally:
        env.close()
    live = {e["id"]: e["aria_label"] for e in obs["elements"] if e["id"]}
    assert {k: live[k] for k in NAMES} == NAMES
    assert {e["id"]: e["aria_label"] for e in extract_static(snapshot)["elements"] if e["id"]} == live


def test_the_bundled_clones_and_official_pages_keep_aria_label_or_title_only():
    assert not browser_env.get_task("login-user").label_names
    assert browser_env.get_task("form-mix").label_names and browser_env.get_task("form-checkout").label_names
    env = browser_env.make_env("login-user").unwrapped
    try:
        obs, _ = env.reset(seed=0)
    finally:
        env.close()
    assert [e["aria_label"] for e in obs["elements"] if e["tag"] == "input"] == ["", ""]


# Boxes that name nothing themselves, laid out as forms lay them out: a label cell, a label div
# after the box, a field div, and two boxes under one caption (the caption names neither).
NEARBY = """<html><body><div id="area">
<table><tr><th>Director</th><td><input id="d"></td></tr><tr><th>Year</th><td><input id="y"></td></tr></table>
<div class="entry"><input id="g"><div class="label">Movie <i>genre</i></div></div>
<div class="field"><div class="label">Released</div><div class="box"><select id="r"><option>1990</option></select></div></div>
<div><span>From / to</span><input id="f"><input id="t"></div>
<div><label for="n">Name</label><input id="n"><span>not this</span></div>
<div><input id="hb" type="hidden"><input id="s" type="submit" value="Go"><span>Send</span></div>
</div></body></html>"""
NEARBY_NAMES = {"d": "Director", "y": "Year", "g": "Movie genre", "r": "Released", "f": "", "t": "", "n": "Name",
                "s": ""}


def test_nearby_labels_name_a_box_by_the_words_beside_it_live_and_static_alike(tmp_path):
    static = {e["id"]: e["aria_label"] for e in extract_static(NEARBY, label_names=True, nearby_labels=True)["elements"]}
    assert {k: static[k] for k in NEARBY_NAMES} == NEARBY_NAMES
    labels_only = {e["id"]: e["aria_label"] for e in extract_static(NEARBY, label_names=True)["elements"]}
    assert {k for k in NEARBY_NAMES if labels_only[k]} == {"n"}
    page, spec = tmp_path / "nearby.html", tmp_path / "nearby.json"
    page.write_text(NEARBY)
    spec.write_text('{"name": "nearby", "submit": "#s", "instructions": [{"fields": [["director", "Lee"]]}], '
                    '"goal": [{"selector": "#d", "check": "value", "field": "director"}]}')
    for mode, want in (("nearby", NEARBY_NAMES), ("labels", {k: labels_only[k] for k in NEARBY_NAMES})):
        env = WebEnv(form_task(page, spec), label_names=mode)
        try:
            obs, _ = env.reset(seed=0)
        finally:
            env.close()
        assert {e["id"]: e["aria_label"] for e in obs["elements"] if e["id"] in want} == want, mode
    with pytest.raises(ValueError, match="label_names must be one of off, labels, nearby"):
        WebEnv(form_task(page, spec), label_names="beside")


def test_an_official_page_reads_nearby_labels_only_when_asked():
    pytest.importorskip("miniwob")
    names = {}
    for mode in (None, "nearby"):
        env = browser_env.make_env("miniwob:multi-layouts", label_names=mode).unwrapped
        try:
            obs, _ = env.reset(seed=0)  # a table: each box's header cell names it
        finally:
            env.close()
        names[mode] = sorted(e["aria_label"] for e in obs["elements"] if e["tag"] == "input")
    assert names == {None: ["", "", ""], "nearby": ["Director", "Genre", "Year"]}
