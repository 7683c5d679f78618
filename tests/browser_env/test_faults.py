"""A killed browser and an endless page script: the environment notices and recovers."""

from __future__ import annotations

import pytest

import browser_env
from browser_env import ActionKind, WebAction
from browser_env.session import PageTimeoutError, browser_launches, browser_processes, kill_browser
from trainers.evaluation.rollout import OraclePolicy, run_episodes

pytestmark = pytest.mark.browser


def test_killed_browser_truncates_the_episode_and_relaunches():
    env = browser_env.make_env("login-user").unwrapped
    try:
        env.reset(seed=0)
        env.step(env.oracle_action())
        pids = browser_processes()
        assert pids, "no Chromium process found for this environment"
        launches = browser_launches()
        assert kill_browser() >= 1
        obs, r, term, trunc, info = env.step({"element": 0, "kind": 0, "field": 0})
        assert trunc and not term and "browser_crashed" in info
        # The next reset relaunches Chromium and the task works again.
        result = run_episodes(env, OraclePolicy(), 3, seed=10)
        assert result["success_rate"] == 1.0
        assert browser_launches() == launches + 1
        assert set(browser_processes()).isdisjoint(pids)
    finally:
        env.close()


def test_endless_script_times_out_with_a_clear_error_and_reset_recovers(make_fixture_env):
    env = make_fixture_env("hang.html", call_timeout=3)
    obs, _ = env.reset(seed=0)
    spin = next(e["ref"] for e in obs["elements"] if e["id"] == "spin")
    with pytest.raises(PageTimeoutError, match="did not answer within 3s"):
        env.step(WebAction(ActionKind.CLICK, spin))
    obs, _ = env.reset(seed=1)
    result = run_episodes(env, OraclePolicy(), 2, seed=1)
    assert result["success_rate"] == 1.0


class _KillsTheBrowser(OraclePolicy):
    """The oracle, except that it kills the browser before its second action in one episode."""

    def __init__(self, seed: int) -> None:
        self.kill_seed, self.seed, self.acted = seed, None, 0

    def begin(self, seed: int) -> None:
        self.seed, self.acted = seed, 0

    def act(self, env, obs, info):
        self.acted += 1
        if self.seed == self.kill_seed and self.acted == 2:
            assert kill_browser() >= 1
            return {"element": 0, "kind": 0, "field": 0}
        return super().act(env, obs, info)


def test_a_crashed_episode_says_so_in_its_row_and_the_summary_counts_it():
    env = browser_env.make_env("login-user").unwrapped
    try:
        result = run_episodes(env, _KillsTheBrowser(seed=11), 3, seed=10)
    finally:
        env.close()
    rows = result["per_episode"]
    assert [r["browser_crash"] for r in rows] == [False, True, False]
    assert not rows[1]["success"] and not rows[1]["step_limit"]
    assert result["browser_crashes"] == 1
    assert [r["success"] for r in rows] == [True, False, True]  # the episode after relaunches and works
