"""One virtual clock (miniwob_html/core/clock.js) for bundled pages, user forms and official pages.

The clock was once written twice (in the page runtime and in the official-page adapter) and the
copies drifted apart; these tests fail if a page kind gets a clock of its own again.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from playwright.sync_api import Error as PlaywrightError

from browser_env import official
from browser_env.env import WebEnv
from browser_env.forms import RUNTIME_JS, form_task
from browser_env.session import PageScriptError
from browser_env.tasks import CLOCK_JS, bundled_tasks

REPO = Path(__file__).resolve().parents[2]
PAGES = Path(__file__).resolve().parent / "pages"
EXAMPLES = REPO / "examples" / "forms"
PROBES = (PAGES / "clock_probe.js").read_text()
KINDS = ["bundled", "form", "official"]
# Virtual ms after a reset; Date reads 2026-01-15T12:00:00Z plus them.
TIMERS_TRACE = [
    ["start", 0, "2026-01-15T12:00:00.000Z", True, 1580601600000, 1580601600000, "function"],
    ["t10", 10],
    ["args", "x", 2, 10],
    ["string", 12],
    ["frame", 16, 16],
    ["outer", 20],
    ["same instant, later id", 20],
    ["inner", 20],
    ["interval", 30],
    ["mid", 45, 45],
    ["t50", 50, 50],
    ["end", 145, 145, 145, "2026-01-15T12:00:00.145Z"],
]
REWIND_TRACE = [
    ["interval", 100],
    ["before", 120],
    ["pending", 250],
    ["after", 0, 1, 0],
    ["next episode", 10, "2026-01-15T12:00:00.010Z"],
]


def _env(kind: str) -> WebEnv:
    if kind == "bundled":
        return WebEnv("click-test")
    if kind == "form":
        return WebEnv(form_task(EXAMPLES / "contact.html", EXAMPLES / "contact.json"))
    pytest.importorskip("miniwob")
    return WebEnv("miniwob:click-test")


def _probe(env: WebEnv, name: str):
    env.reset(seed=0)
    return env.page.evaluate(f"({PROBES}).{name}()")


@pytest.mark.browser
@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_of_page_runs_the_same_clock(kind):
    env = _env(kind)
    try:
        assert _probe(env, "timers") == TIMERS_TRACE
        assert _probe(env, "rewind") == REWIND_TRACE
    finally:
        env.close()


@pytest.mark.browser
@pytest.mark.parametrize("kind", KINDS)
def test_a_rewind_runs_out_an_animation_in_few_frames_and_the_next_episode_draws_every_16_ms(kind):
    env = _env(kind)
    try:
        in_episode, settled, progress, after = _probe(env, "settleFrames")
    finally:
        env.close()
    assert in_episode == [16, 32]
    # From 32 ms to the end at 1000 ms: frames at 48 (scheduled before the rewind), then 250 ms apart.
    assert progress == 1 and settled == 5
    assert after == [16]


@pytest.mark.browser
def test_a_throwing_timer_fails_a_bundled_step_but_is_a_fault_on_an_official_page():
    arm = """() => {
        window.__ran = false;
        setTimeout(function () { throw new Error('timer exploded'); }, 10);
        setTimeout(function () { window.__ran = true; }, 20);
    }"""
    env = _env("bundled")
    try:
        env.reset(seed=0)
        env.page.evaluate(arm)
        with pytest.raises(PlaywrightError, match="timer exploded"):  # the runtime lets it propagate, as it always did
            env.page.evaluate("() => QWEB.advanceClock(100)")
        assert env.page.evaluate("() => window.__ran") is False
    finally:
        env.close()
    env = _env("official")
    try:
        env.reset(seed=0)
        env.page.evaluate(arm)
        status = env.page.evaluate("() => { QWEB.advanceClock(100); return QWEB.status(); }")
        assert status["error"] == "timer exploded" and status["done"] and not status["success"]
        assert env.page.evaluate("() => window.__ran") is True  # the other timers still run
    finally:
        env.close()


@pytest.mark.browser
def test_a_page_without_the_clock_is_a_clear_error(make_fixture_env):
    env = make_fixture_env("no-clock.html")
    with pytest.raises(PageScriptError, match="load core/clock.js before core/runtime.js"):
        env.reset(seed=0)


def _scripts(html: str) -> list[str]:
    """The page's scripts in order: a src, or 'inline'."""
    return [m.group(1) or "inline" for m in re.finditer(r"<script\b(?:[^>]*\bsrc=\"([^\"]+)\")?[^>]*>", html)]


def test_the_clock_is_loaded_before_the_runtime_everywhere():
    for spec in bundled_tasks().values():
        scripts = _scripts((spec.root / spec.page).read_text())
        assert scripts[:2] == ["../core/clock.js", "../core/runtime.js"], spec.name
    for page in PAGES.glob("*.html"):
        if page.name != "no-clock.html" and "runtime.js" in page.read_text():
            assert _scripts(page.read_text())[:2] == ["/miniwob/core/clock.js", "/miniwob/core/runtime.js"], page
    assert form_task(EXAMPLES / "contact.html", EXAMPLES / "contact.json").init_scripts[:2] == (CLOCK_JS, RUNTIME_JS)


def test_official_pages_get_the_clock_before_the_adapter():
    pytest.importorskip("miniwob")
    for spec in official.official_tasks().values():
        assert spec.init_scripts == (CLOCK_JS, official.ADAPTER_JS), spec.name


def test_no_script_but_the_clock_defines_a_clock():
    # Alongside the behavioural test above: a second copy would show here first.
    clock_words = re.compile(r"VirtualDate|window\.Date\s*=|performance\.now\s*=|window\.(setTimeout|setInterval)\s*=")
    scripts = [p for d in ("miniwob_html", "browser_env", "examples") for p in (REPO / d).rglob("*.js")]
    assert RUNTIME_JS in scripts and official.ADAPTER_JS in scripts and CLOCK_JS in scripts
    defining = sorted(str(p.relative_to(REPO)) for p in scripts if clock_words.search(p.read_text()))
    assert defining == ["miniwob_html/core/clock.js"]
