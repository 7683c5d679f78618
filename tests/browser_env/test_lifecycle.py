"""close() frees the browser whatever the call order; an env belongs to the thread that made it."""

from __future__ import annotations

import threading
import time

import pytest

import browser_env
from browser_env import session
from browser_env.session import WrongThreadError, browser_processes

pytestmark = pytest.mark.browser


@pytest.fixture
def make_env():
    """Envs of click-test, made with no browser running; whatever a failed test left open is closed."""
    assert session._shared.users == 0, "an env of an earlier test still holds the browser"
    made = []

    def make():
        made.append(browser_env.make_env("click-test").unwrapped)
        return made[-1]

    yield make
    for env in made:
        env.close()
    assert session._shared.users == 0


def _running() -> bool:
    return bool(browser_processes())


def _exited(seconds: float = 10.0) -> bool:
    """Whether this process's Chromium exits within ``seconds`` (its processes leave /proc)."""
    end = time.monotonic() + seconds
    while _running():
        if time.monotonic() > end:
            return False
        time.sleep(0.05)
    return True


def test_close_twice(make_env):
    env = make_env()
    env.reset(seed=0)
    assert _running()
    env.close()
    env.close()
    assert _exited()


def test_reset_after_close_opens_again_and_the_next_close_frees_it(make_env):
    env = make_env()
    env.reset(seed=0)
    env.close()
    assert _exited()
    obs, _ = env.reset(seed=1)  # a closed env may be used again, as gymnasium envs are
    assert obs["elements"] and _running()
    env.close()
    assert _exited() and session._shared.users == 0
    env.close()


def test_a_closed_and_reopened_env_does_not_keep_the_browser_from_others(make_env):
    leaky = make_env()
    leaky.reset(seed=0)
    leaky.close()
    leaky.reset(seed=0)
    leaky.close()
    other = make_env()
    other.reset(seed=0)
    other.close()
    assert _exited()  # with the count out of step, no later close ever freed it


@pytest.mark.parametrize("order", ["first-first", "first-last"])
def test_two_envs_closed_in_either_order(make_env, order):
    a, b = make_env(), make_env()
    first, last = (a, b) if order == "first-first" else (b, a)
    try:
        a.reset(seed=0)
        b.reset(seed=1)
        main = browser_processes()[0]
        first.close()
        assert browser_processes()[0] == main  # the other env still uses it
        last.step({"element": 0, "kind": 0, "field": 0})
        first.close()
    finally:
        first.close()
        last.close()
    assert _exited()


def _in_thread(fn):
    """Run ``fn`` in another thread; what it raised (or None)."""
    caught = []

    def run():
        try:
            fn()
        except BaseException as exc:  # noqa: BLE001 - the test inspects it
            caught.append(exc)

    t = threading.Thread(target=run)
    t.start()
    t.join(60)
    return caught[0] if caught else None


def test_an_env_driven_from_another_thread_says_whose_it_is(make_env):
    env = make_env()
    try:
        env.reset(seed=0)
        for call in (lambda: env.step({"element": 0, "kind": 0, "field": 0}), lambda: env.reset(seed=1),
                     env.oracle_action, env.close, lambda: env.page):
            err = _in_thread(call)
            assert isinstance(err, WrongThreadError), repr(err)
            assert "belongs to the thread that made it" in str(err) and "\n" not in str(err)
        env.step({"element": 0, "kind": 0, "field": 0})  # its own thread still drives it
    finally:
        env.close()


def test_an_env_made_in_another_thread_while_the_browser_runs_here(make_env):
    env = make_env()
    try:
        env.reset(seed=0)

        def other():
            mine = browser_env.make_env("click-test").unwrapped
            try:
                mine.reset(seed=0)
            finally:
                mine.close()

        err = _in_thread(other)
        assert isinstance(err, WrongThreadError) and "driven from thread" in str(err), repr(err)
        assert session._shared.users == 1  # the failed env holds nothing
    finally:
        env.close()
