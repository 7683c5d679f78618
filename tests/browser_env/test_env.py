"""The gymnasium environment over every bundled task, in a real headless Chromium."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import browser_env
from browser_env import ActionKind, WebAction
from browser_env.session import PageScriptError
from trainers.evaluation.rollout import OraclePolicy, RandomPolicy, run_episodes

pytestmark = pytest.mark.browser
TASKS = sorted(browser_env.bundled_tasks())


@pytest.fixture(scope="module")
def envs():
    made = {}

    def get(task):
        if task not in made:
            made[task] = browser_env.make_env(task).unwrapped
        return made[task]

    yield get
    for env in made.values():
        env.close()


@pytest.mark.parametrize("task", TASKS)
def test_check_env_passes(task, envs):
    check_env(envs(task), skip_render_check=True)


@pytest.mark.parametrize("task", TASKS)
def test_oracle_solves_every_seed(task, envs):
    result = run_episodes(envs(task), OraclePolicy(), episodes=100, seed=0)
    failed = [r["seed"] for r in result["per_episode"] if not r["success"]]
    assert not failed, f"oracle failed on seeds {failed[:10]}"


@pytest.mark.parametrize("task", TASKS)
def test_random_policy_is_far_below_the_oracle(task, envs):
    if browser_env.get_task(task).trivial:
        pytest.skip("trivial task")
    result = run_episodes(envs(task), RandomPolicy(), episodes=40, seed=1000)
    assert result["success_rate"] <= 0.5


@pytest.mark.parametrize("task", TASKS)
def test_seeded_reset_is_reproducible(task, envs):
    env = envs(task)
    obs_a, info_a = env.reset(seed=123)
    steps_a = [env.step(a)[:3] for a in _oracle_prefix(env, 2)]
    obs_b, info_b = env.reset(seed=123)
    steps_b = [env.step(a)[:3] for a in _oracle_prefix(env, 2)]
    assert info_a["instruction"] == info_b["instruction"]
    assert _strip(obs_a) == _strip(obs_b)
    assert [(_strip(o), r, t) for o, r, t in steps_a] == [(_strip(o), r, t) for o, r, t in steps_b]


def _oracle_prefix(env, n):
    for _ in range(n):
        a = env.oracle_action()
        if a is None:
            return
        yield a


def _strip(obs):
    return [(e["ref"], e["tag"], e["text"], e["value"], tuple(e["bbox"].tolist())) for e in obs["elements"]], obs["fields"]


def test_rewards_and_step_limit(envs):
    env = envs("enter-text")
    obs, info = env.reset(seed=5)
    box = next(i for i, e in enumerate(obs["elements"]) if e["tag"] == "input")
    # Clicking the box never ends the episode: -0.1 per step, then -1 at the limit, which ends the
    # task (terminated: a learner must not bootstrap past a failure), never truncated.
    rewards = []
    for _ in range(env.max_steps):
        obs, r, term, trunc, info = env.step({"element": box, "kind": 0, "field": 0})
        rewards.append(r)
    assert rewards[:-1] == [-0.1] * (env.max_steps - 1)
    assert rewards[-1] == -1.0 and term and not trunc and not info["success"] and info["step_limit"]


def test_dense_reward_adds_the_potential_difference():
    env = browser_env.make_env("enter-text", dense_reward=True, gamma=0.9).unwrapped
    try:
        env.reset(seed=2)
        _, r, *_ , info = env.step(env.oracle_action())
        assert info["potential"] == 1.0
        assert r == pytest.approx(-0.1 + 0.9 * 1.0)
    finally:
        env.close()


def test_invalid_actions_are_steps_not_crashes(envs):
    env = envs("enter-text")
    obs, _ = env.reset(seed=1)
    n = len(obs["elements"])
    _, r, term, trunc, info = env.step({"element": n + 3, "kind": 0, "field": 0})
    assert "outside the tree" in info["invalid_action"] and r == -0.1 and not term
    button = next(i for i, e in enumerate(obs["elements"]) if e["tag"] == "button")
    _, _, _, _, info = env.step({"element": button, "kind": 1, "field": 0})
    assert "does not take text" in info["invalid_action"]
    _, _, _, _, info = env.step(WebAction(ActionKind.CLICK, ref=9999))
    assert "no element with ref" in info["invalid_action"]


def test_action_on_a_removed_element_is_invalid(make_fixture_env):
    env = make_fixture_env("leaves.html")
    obs, _ = env.reset(seed=0)
    vanish = next(e["ref"] for e in obs["elements"] if e["id"] == "vanish")
    env.step(WebAction(ActionKind.CLICK, vanish))
    _, r, term, _, info = env.step(WebAction(ActionKind.CLICK, vanish))
    assert "no longer in the page" in info["invalid_action"] and not term


@pytest.mark.parametrize("link", ["away", "popup", "opener"])
def test_leaving_the_page_fails_the_episode(make_fixture_env, link):
    env = make_fixture_env("leaves.html")
    obs, _ = env.reset(seed=0)
    ref = next(e["ref"] for e in obs["elements"] if e["id"] == link)
    _, r, term, trunc, info = env.step(WebAction(ActionKind.CLICK, ref))
    assert term and r == -1.0 and not info["success"] and info["navigated"]
    assert len(env._session.context.pages) == 1  # no window escaped the environment
    # The next reset loads the task page again and the episode works.
    env.reset(seed=1)
    result = run_episodes(env, OraclePolicy(), 1, seed=1)
    assert result["success_rate"] == 1.0


def test_page_script_errors_surface_with_the_pages_message(make_fixture_env):
    env = make_fixture_env("broken-setup.html")
    with pytest.raises(PageScriptError, match="setup exploded on purpose"):
        env.reset(seed=0)
    env = make_fixture_env("leaves.html")
    obs, _ = env.reset(seed=0)
    ref = next(e["ref"] for e in obs["elements"] if e["id"] == "throw")
    with pytest.raises(PageScriptError, match="handler exploded"):
        env.step(WebAction(ActionKind.CLICK, ref))


def test_pages_cannot_reach_the_network(make_fixture_env):
    env = make_fixture_env("leaves.html")
    env.reset(seed=0)
    result = env.page.evaluate(
        "() => fetch('http://example.com/x').then(() => 'reached').catch(e => 'blocked: ' + e.message)"
    )
    assert result.startswith("blocked")
    assert any("example.com" in u for u in env._session.sandbox.blocked)
    # Nor local files outside the mounted folder.
    result = env.page.evaluate("() => fetch('/miniwob/../../etc/passwd').then(r => r.status).catch(() => 'blocked')")
    assert result == "blocked"


def test_acted_marks_the_elements_whose_actions_changed_the_page(envs):
    env = envs("click-tab")
    obs, _ = env.reset(seed=10000020)
    assert not any(e["acted"] for e in obs["elements"])
    tabs = [i for i, e in enumerate(obs["elements"]) if e["id"].startswith("tab") and e["tag"] == "span"]
    obs, *_ = env.step({"element": tabs[0], "kind": 0, "field": 0})  # the tab already shown: nothing changes
    assert not any(e["acted"] for e in obs["elements"])
    obs, *_ = env.step({"element": tabs[1], "kind": 0, "field": 0})
    obs, _, _, _, info = env.step({"element": tabs[2], "kind": 1, "field": 0})  # typing into a tab: invalid
    assert info["invalid_action"]
    assert [e["id"] for e in obs["elements"] if e["acted"]] == ["tab1"]  # the panels changed; the mark stays
    obs, *_ = env.step({"element": tabs[2], "kind": 0, "field": 0})
    assert [e["id"] for e in obs["elements"] if e["acted"]] == ["tab1", "tab2"]
    obs, _ = env.reset(seed=10000020)
    assert not any(e["acted"] for e in obs["elements"])  # reset forgets
    env = envs("login-user")
    obs, _ = env.reset(seed=4, options={"warm_start_p": 1.0})
    assert not any(e["acted"] for e in obs["elements"])  # the oracle's warm start is not the agent's


def test_warm_start_and_goal_subset(envs):
    env = envs("login-user")
    obs, info = env.reset(seed=4, options={"warm_start_p": 1.0})
    assert info["potential"] == 1.0  # every field pre-filled by the oracle
    obs, info = env.reset(seed=4, options={"goal_subset": [0]})
    obs, r, term, _, info = env.step(env.oracle_action())
    assert term and info["success"] and r == 1.0  # sub-goal reached ends the episode


def test_goal_subset_with_the_pages_end_waits_for_its_submit(envs):
    env = envs("book-flight-form")
    env.reset(seed=5, options={"goal_subset": [0], "goal_subset_end": True})
    obs, r, term, _, info = env.step(env.oracle_action())  # types the origin: the item holds
    assert info["satisfied"] == [True] and not term  # but the sub-goal still wants Search
    def search(obs):
        return {"element": next(i for i, e in enumerate(obs["elements"]) if e["id"] == "search"), "kind": 0, "field": 0}

    obs, r, term, _, info = env.step(search(obs))
    assert term and info["success"] and r == 1.0
    obs, _ = env.reset(seed=5, options={"goal_subset": [], "goal_subset_end": True})  # "just submit"
    obs, r, term, _, info = env.step(search(obs))
    assert term and info["success"]
    obs, _ = env.reset(seed=5, options={"goal_subset": [1], "goal_subset_end": True})  # To still empty at Search
    obs, r, term, _, info = env.step(search(obs))
    assert term and not info["success"] and r == -1.0


def test_goal_subset_instruction_shows_only_the_sub_goals_fields(envs):
    env = envs("book-flight-form")
    obs, info = env.reset(seed=5)
    keys = [f["key"] for f in obs["fields"]]
    assert len(keys) == 3 and [g["field"] for g in info["goal"]] == keys
    obs, info = env.reset(seed=5, options={"goal_subset": [1], "goal_subset_end": True, "goal_subset_instruction": True})
    assert [f["key"] for f in obs["fields"]] == [keys[1]]  # only the destination is asked for
    assert len(info["instruction"]) == 3  # info keeps the page's whole instruction
    action = env.oracle_action()
    assert action["kind"] == 1 and action["field"] == 0  # the page's field 1 is shown as field 0
    obs, r, term, _, info = env.step(action)
    assert info["satisfied"] == [True] and not term
    obs, _ = env.reset(seed=5)
    assert [f["key"] for f in obs["fields"]] == keys  # the next plain episode asks for everything again


def test_render_gives_an_rgb_array():
    env = browser_env.make_env("click-test", render_mode="rgb_array")
    try:
        env.reset(seed=0)
        frame = env.render()
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
        assert frame.std() > 0
    finally:
        env.close()
        env.close()  # safe twice


def test_goal_subset_of_items_that_already_hold_falls_back_to_the_whole_goal(envs):
    env = envs("social-media-all")
    _, info = env.reset(seed=3)
    held = [i for i, ok in enumerate(info["satisfied"]) if ok]
    assert held, "social-media-all starts with the 'stays off' items holding"
    _, info = env.reset(seed=3, options={"goal_subset": held})
    obs, r, term, _, info = env.step({"element": 0, "kind": 0, "field": 0})
    assert not term and r == -0.1  # not a free success
