"""The procedurally generated form families (``form-<family>``), in a real headless Chromium.

Beyond the generic checks every bundled task passes (tests/browser_env/test_env.py): the oracle
solves seeds of every block, wrong values and early or wrong submits fail, pages differ between
seeds and not within one, test-block values never reach training pages, and every variation
axis the families claim shows up, counted from the page itself.
"""

from __future__ import annotations

import collections
import json

import numpy as np
import pytest

import browser_env
from trainers.run.seeding import TEST_SEED_BASE, VALIDATION_SEED_BASE, test_seed, train_seed, validation_seed

pytestmark = pytest.mark.browser
FAMILIES = ["login", "signup", "contact", "search", "checkout", "flight"]
KEYS = {
    "login": ["username", "password"], "signup": ["name", "email", "username", "password"],
    "contact": ["name", "email", "message"], "search": ["query", "category"],
    "checkout": ["name", "street", "city", "zip"], "flight": ["from", "to", "date"],
}
SPREAD = 2_654_435  # seeds far apart inside a block, not neighbours only
ID_PREFIXES = {"pg", "frm", "main", "f1", "site", "acct"}  # a page may prefix every id with one

# Tokens of the semantic ids and names the families use for each key (an id made of random
# characters carries none of them).
SEMANTIC = {
    "username": {"username", "user", "login", "uid", "account", "new", "nick", "handle", "name"},
    "password": {"password", "pass", "pwd", "passwd", "user", "new", "confirm", "password2", "repeat"},
    "email": {"email", "mail", "address", "user", "contact", "reply", "to"},
    "name": {"name", "fullname", "full", "your", "contact", "sender", "ship", "recipient"},
    "message": {"message", "msg", "comments", "body", "enquiry"},
    "query": {"q", "query", "search", "keywords", "term"},
    "category": {"category", "cat", "dept", "department"},
    "street": {"street", "address", "address1", "addr", "line1"},
    "city": {"city", "town", "locality", "addr"},
    "zip": {"zip", "postcode", "postal", "code", "zipcode", "addr"},
    "from": {"from", "origin", "flight", "depart", "city", "src"},
    "to": {"to", "destination", "flight", "arrive", "city", "dst"},
    "date": {"date", "depart", "departure", "travel", "when"},
}

# What one page shows, read from its DOM (in the page, after a reset).
FEATURES_JS = """() => {
  const main = document.querySelector('[data-fg="submit"]').closest('form');
  const controls = Array.from(main.querySelectorAll('[data-fg]')).filter(e => e.getAttribute('data-fg') !== 'submit');
  const naming = controls.map(c => {
    if (c.id && document.querySelector('label[for="' + c.id + '"]')) return 'label';
    if (c.closest('label')) return 'wrap';
    if (c.getAttribute('aria-label')) return 'aria';
    const shown = (c.parentElement.closest('td, div, label') || c.parentElement).innerText.trim();
    if (c.getAttribute('placeholder') && !shown) return 'placeholder';
    return 'text';
  });
  const tops = controls.map(c => Math.round(c.getBoundingClientRect().top));
  const sub = main.querySelector('[data-fg="submit"]');
  const others = Array.from(document.querySelectorAll('#area form')).filter(f => f !== main);
  const typed = Array.from(main.querySelectorAll('input, textarea')).filter(i => !i.hasAttribute('data-fg')
    && ['', 'text', 'tel', 'email', 'search', 'password'].includes((i.getAttribute('type') || '').toLowerCase()));
  return {
    slots: controls.map(c => c.getAttribute('data-fg')),
    naming: naming,
    ids: controls.map(c => c.id), names: controls.map(c => c.getAttribute('name')),
    classes: controls.map(c => c.className),
    table: Boolean(main.querySelector('table')), fieldset: Boolean(main.querySelector('fieldset')),
    columns: new Set(tops).size < tops.length,
    labels: controls.map(c => (c.id && document.querySelector('label[for="' + c.id + '"]') || {}).textContent
      || c.getAttribute('placeholder') || c.getAttribute('aria-label') || c.parentElement.textContent.trim()),
    submit_tag: sub.tagName.toLowerCase(), submit_words: (sub.value || sub.textContent).trim(),
    site_search: others.some(f => f.querySelector(
      'input[type=search], input[placeholder^="Search"], input[aria-label^="Search"]')),
    second_form: others.some(f => f.querySelector('div')),  // a titled second form, not the bare site search
    extra_buttons: Array.from(main.querySelectorAll('button[type=button]')).filter(b => !b.closest('.fg-widget')).length,
    links: main.querySelectorAll('a[href]:not([role=button])').length,
    checkboxes: main.querySelectorAll('input[type=checkbox]').length,
    unnamed_boxes: typed.length,
    options: Array.from(document.querySelectorAll('#area option')).map(o => o.textContent),
    outside: (() => { const w = document.getElementById('wrap').getBoundingClientRect();
      return Array.from(document.querySelectorAll('#area *')).filter(e => e.checkVisibility()).filter(e => {
        const r = e.getBoundingClientRect(); return r.bottom > w.bottom + 0.5 || r.right > w.right + 0.5; }).length; })(),
    html: html ? document.getElementById('area').innerHTML : null,
  };
}"""

RESET_MANY_JS = ("(arg) => arg.seeds.map(s => { const d = window.QWEB.reset(s, {}); const html = arg.html;"
                 " return [d.fields, (" + FEATURES_JS.replace("() =>", "(html) =>", 1) + ")(html)]; })")


@pytest.fixture(scope="module")
def envs():
    made = {}

    def get(family):
        if family not in made:
            made[family] = browser_env.make_env(f"form-{family}").unwrapped
        return made[family]

    yield get
    for env in made.values():
        env.close()


def pages(env, seeds, html=False):
    """``(fields, features)`` of each seed's page, reset in the page itself (no steps, so fast)."""
    env.reset(seed=0)
    out = env.page.evaluate(RESET_MANY_JS, {"seeds": list(seeds), "html": html})
    env.reset(seed=0)  # hand the page back to the driver's bookkeeping
    return out


def max_elements(family):
    """The most elements a page of the family has, as its task JSON says."""
    spec = browser_env.get_task(f"form-{family}")
    return json.loads((spec.root / spec.page).with_suffix(".json").read_text())["max_elements"]


def index_of(env, obs, selector):
    """The observation index of the element a selector names (matched by tag and box)."""
    tag, box = env.page.evaluate(
        "s => { const e = document.querySelector(s); const r = e.getBoundingClientRect();"
        " return [e.tagName.toLowerCase(), [r.x, r.y, r.width, r.height]]; }", selector)
    for i, e in enumerate(obs["elements"]):
        if e["tag"] == tag and np.allclose(e["bbox"], box, atol=0.01):
            return i
    raise AssertionError(f"{selector} not in the observation")


def fill_with_oracle(env, seed):
    """Reset and let the oracle fill every field, stopping before its submit click."""
    obs, info = env.reset(seed=seed)
    for _ in range(40):
        submit = index_of(env, obs, '[data-fg="submit"]')
        a = env.oracle_action()
        if a["element"] == submit and a["kind"] == 0:
            return obs, submit
        obs, _, term, _, info = env.step(a)
        assert not term
    raise AssertionError("the oracle never reached the submit")


INSIDE_JS = """() => { const w = document.getElementById('wrap').getBoundingClientRect();
  return Array.from(document.querySelectorAll('#area *')).filter(e => e.checkVisibility()).filter(e => {
    const r = e.getBoundingClientRect(); return r.bottom > w.bottom + 0.5 || r.right > w.right + 0.5; }).length; }"""


@pytest.mark.parametrize("family", FAMILIES)
def test_oracle_solves_seeds_of_every_block_within_the_caps(family, envs):
    env = envs(family)
    spec = browser_env.get_task(f"form-{family}")
    seeds = [train_seed(0, i * 37) for i in range(10)] + [validation_seed(i) for i in range(5)] + [test_seed(i) for i in range(5)]
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        assert [k for k, _ in info["instruction"]] == KEYS[family]
        assert len(KEYS[family]) <= spec.max_fields
        for _ in range(spec.max_steps):
            assert len(obs["elements"]) <= max_elements(family) < 100, (seed, len(obs["elements"]))
            assert env.page.evaluate(INSIDE_JS) == 0, f"seed {seed}: elements outside the 320x420 page"
            obs, r, term, trunc, info = env.step(env.oracle_action())
            if term:
                break
        assert info["success"] and r == 1.0, f"seed {seed}: {info}"


@pytest.mark.parametrize("family", FAMILIES)
def test_a_wrong_value_fails(family, envs):
    env = envs(family)
    for seed in (3, 4):
        obs, submit = fill_with_oracle(env, seed)
        first = KEYS[family][0]
        box = index_of(env, obs, f'[data-fg="{first}"]')
        obs, *_ = env.step({"element": box, "kind": 1, "field": 1})  # the second field's value, in the first's box
        _, r, term, _, info = env.step({"element": index_of(env, obs, '[data-fg="submit"]'), "kind": 0, "field": 0})
        assert term and not info["success"] and r == -1.0


@pytest.mark.parametrize("family", FAMILIES)
def test_submitting_early_or_another_form_fails(family, envs):
    env = envs(family)
    obs, _ = env.reset(seed=7)
    _, r, term, _, info = env.step({"element": index_of(env, obs, '[data-fg="submit"]'), "kind": 0, "field": 0})
    assert term and not info["success"] and r == -1.0
    tried = 0
    for seed in range(40):
        obs, _ = fill_with_oracle(env, seed)
        other = env.page.evaluate("() => { const m = document.querySelector('[data-fg=\"submit\"]').closest('form');"
                                  " const f = Array.from(document.querySelectorAll('#area form')).find(x => x !== m);"
                                  " if (!f) return null;"
                                  " f.querySelector('[type=submit], a[role=button]').id = 'qweb-other-submit'; return true; }")
        if not other:
            continue
        _, r, term, _, info = env.step({"element": index_of(env, obs, "#qweb-other-submit"), "kind": 0, "field": 0})
        assert term and not info["success"] and r == -1.0, seed
        tried += 1
        if tried == 3:
            break
    assert tried == 3


@pytest.mark.parametrize("family", FAMILIES)
def test_pages_differ_between_seeds_and_not_within_one(family, envs):
    env = envs(family)
    out = pages(env, [11, 12, 11] + list(range(100, 110)), html=True)
    (_, a), (_, b), (_, again) = out[:3]
    assert a["html"] == again["html"]
    assert a["html"] != b["html"]
    looks = {(tuple(p["labels"]), tuple(p["slots"]), p["table"], p["fieldset"], p["columns"]) for _, p in out[3:]}
    assert len(looks) >= 9  # labels, order or layout differ on nearly every pair of pages


@pytest.mark.parametrize("family", FAMILIES)
def test_test_block_values_never_reach_training_pages(family, envs):
    env = envs(family)
    train = pages(env, [(i * SPREAD) % VALIDATION_SEED_BASE for i in range(1500)])
    valid = pages(env, [VALIDATION_SEED_BASE + i * SPREAD for i in range(300)])
    test = pages(env, [TEST_SEED_BASE + (i * SPREAD) % (2**31 - 1 - TEST_SEED_BASE) for i in range(600)])
    values = [{v for fields, _ in block for _, v in fields} for block in (train, valid, test)]
    assert not values[2] & values[0] and not values[2] & values[1] and not values[1] & values[0]
    for fields, _ in test:
        for key, v in fields:
            if key not in ("from", "to"):  # airports are split by their code, names follow
                assert _bucket(v) in (8, 9), (key, v)
    shown_in_training = {o for _, p in train for o in p["options"]}
    assert not values[2] & shown_in_training
    # Every key varies widely within a block.
    for i, key in enumerate(KEYS[family]):
        assert len({fields[i][1] for fields, _ in test}) >= 3, key


def _bucket(text: str) -> int:
    """The held-out rule of miniwob_html/tasks/form-values.js: FNV-1a 32 of the lower-cased text, mod 10."""
    h = 0x811C9DC5
    for ch in text.lower():
        h = ((h ^ ord(ch)) * 0x01000193) & 0xFFFFFFFF
    return h % 10


def _semantic(key, token):
    parts = set(token.replace("_", "-").split("-")) - ID_PREFIXES
    return bool(parts & SEMANTIC[key])


@pytest.mark.parametrize("family", FAMILIES)
def test_every_variation_axis_occurs(family, envs):
    env = envs(family)
    out = pages(env, range(2000, 2200))
    count = collections.Counter()
    for fields, p in out:
        keys = [k for k, _ in fields]
        count.update(f"naming:{m}" for m in set(p["naming"]))
        slots = [s.removesuffix("-confirm") for s in p["slots"]]
        count["order:changed"] += [s for s in p["slots"] if not s.endswith("-confirm")] != keys
        for kind, attr in (("id", "ids"), ("name", "names")):
            for slot, token in zip(slots, p[attr], strict=True):
                count[f"{kind}:" + ("absent" if not token else "semantic" if _semantic(slot, token) else "random")] += 1
        count["class:absent" if not any(p["classes"]) else "class:present"] += 1
        count["layout:table"] += p["table"]
        count["layout:fieldset"] += p["fieldset"]
        count["layout:columns"] += p["columns"] and not p["table"]
        count["layout:one-column"] += not (p["columns"] or p["table"] or p["fieldset"])
        count[f"submit:{p['submit_tag']}"] += 1
        for d in ("site_search", "second_form", "extra_buttons", "links", "checkboxes", "unnamed_boxes"):
            count[f"distractor:{d}"] += bool(p[d])
    assert not [i for i, (_, p) in enumerate(out) if p["outside"]], "elements outside the 320x420 page"
    words = {p["submit_words"] for _, p in out}
    labels = collections.Counter(lab for _, p in out for lab in p["labels"])
    print(family, dict(count), len(words))
    for axis in ("naming:label", "naming:wrap", "naming:placeholder", "naming:aria", "naming:text", "order:changed",
                 "id:absent", "id:semantic", "id:random", "name:absent", "name:semantic", "name:random",
                 "class:absent", "class:present", "layout:table", "layout:fieldset", "layout:columns", "layout:one-column",
                 "submit:button", "submit:input", "submit:a", "distractor:site_search", "distractor:second_form",
                 "distractor:extra_buttons", "distractor:links", "distractor:checkboxes"):
        assert count[axis] >= 5, (axis, count[axis])
    if family in ("signup", "contact", "checkout"):
        assert count["distractor:unnamed_boxes"] >= 5
    assert len(words) >= 5 and len(labels) >= 4 * len(KEYS[family])


def test_flight_widgets_vary(envs):
    env = envs("flight")
    seen = collections.Counter()
    for seed in range(30):
        obs, info = env.reset(seed=seed)
        goal = [g["field"] for g in info["goal"]]
        want = int(info["instruction"][2][1][:2])
        calendar = env.page.evaluate("() => document.querySelector('[data-fg=\"date\"]').readOnly")
        seen["date:calendar" if calendar else "date:typed"] += 1
        box = index_of(env, obs, '[data-fg="from"]')
        obs, _, _, _, info = env.step({"element": box, "kind": 1, "field": 0})
        menu = [e["text"] for e in obs["elements"] if e["tag"] == "li"]
        assert menu, f"seed {seed}: typing an airport opened no menu"
        seen["autocomplete:lenient" if info["satisfied"][goal.index("from")] else "autocomplete:strict"] += 1
        seen["menu:" + ("code-first" if menu[0][3:6] == " - " else "with-region" if "," in menu[0] else "city-code")] += 1
        if calendar:
            seen["calendar:other-month" if want > 1 else "calendar:january"] += 1
    print(dict(seen))
    for axis in ("date:calendar", "date:typed", "autocomplete:lenient", "autocomplete:strict", "menu:code-first",
                 "menu:with-region", "menu:city-code", "calendar:other-month"):
        assert seen[axis] >= 2, (axis, seen)


def test_the_element_cap_and_page_size_hold_with_pop_ups_open(envs):
    env = envs("flight")
    most = 0
    for seed in range(40):
        obs, _ = env.reset(seed=seed)
        box = env.page.evaluate("() => { const d = document.querySelector('[data-fg=\"date\"]');"
                                " return d.readOnly; }")
        if not box:
            continue
        obs, *_ = env.step({"element": index_of(env, obs, '[data-fg="date"]'), "kind": 0, "field": 0})
        most = max(most, len(obs["elements"]))
        assert env.page.evaluate(INSIDE_JS) == 0, seed
    assert 60 <= most <= max_elements("flight") < 100


@pytest.mark.browser
def test_the_training_mixture_draws_five_families_and_never_the_held_out_one():
    env = browser_env.make_env("form-mix")
    try:
        drawn = collections.Counter()
        for seed in range(60):
            obs, _ = env.reset(seed=train_seed(0, seed))
            drawn[tuple(f["key"] for f in obs["fields"])] += 1
        assert set(drawn) == {("username", "password"), ("name", "email", "username", "password"),
                              ("name", "email", "message"), ("query", "category"), ("from", "to", "date")}
        assert ("name", "street", "city", "zip") not in drawn  # form-checkout is the family left out
        assert min(drawn.values()) >= 4  # uniform enough over 60 pages
        wins = 0
        for seed in range(10):  # the oracle of whichever family was drawn solves it
            obs, info = env.reset(seed=validation_seed(seed))
            done = False
            while not done:
                obs, _, terminated, truncated, info = env.step(env.unwrapped.oracle_action())
                done = terminated or truncated
            wins += info["success"]
        assert wins == 10
    finally:
        env.close()
