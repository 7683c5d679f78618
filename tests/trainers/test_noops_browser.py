"""With ``avoid_noops`` a greedy policy never repeats an action that left a real page unchanged."""

from __future__ import annotations

import pytest
import torch

from agent import QWeb, QWebConfig, Vocabulary, page_key
from browser_env import make_env
from trainers.evaluation.policy import GreedyPolicy

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("avoid", [False, True])
def test_untrained_greedy_policy_stalls_only_without_the_memory(avoid: bool) -> None:
    torch.manual_seed(0)
    config = QWebConfig()
    policy = GreedyPolicy(QWeb(config), Vocabulary(), config, avoid_noops=avoid)
    env = make_env("book-flight-form")
    repeats = steps = 0
    try:
        for seed in range(3):
            policy.begin(seed)
            obs, info = env.reset(seed=seed)
            seen: set[tuple[int, tuple[int, int, int]]] = set()
            done = False
            while not done:
                action = policy.act(env, obs, info)
                key = page_key(obs)
                move = (action["element"], action["kind"], action["field"] if action["kind"] else 0)
                obs, _, terminated, truncated, info = env.step(action)
                done = terminated or truncated
                steps += 1
                if page_key(obs) == key and not done:
                    repeats += (key, move) in seen
                    seen.add((key, move))
    finally:
        env.close()
    if avoid:
        assert repeats == 0
    else:
        assert repeats > 0, "the untrained net was expected to repeat a no-op (the case the memory is for)"


def test_record_takes_the_actions_eval_takes(tmp_path) -> None:
    """`qweb record` of a policy with the no-op memory replays `qweb eval`'s episode, step for step.

    The recorder once asked the network for its argmax directly, so a policy trained with
    --avoid-noops (or recorded with --avoid-loops) looped in the trace where eval moved on.
    """
    import json

    from trainers.evaluation.record import record
    from trainers.evaluation.rollout import run_episodes

    torch.manual_seed(0)
    config = QWebConfig()
    policy = GreedyPolicy(QWeb(config), Vocabulary(), config, avoid_noops=True)
    env = make_env("book-flight-form")
    try:
        evaluated = run_episodes(env, policy, 1, seed=3)["per_episode"][0]
        recorded = record(env, policy, 1, tmp_path, seed=3)[0]
    finally:
        env.close()
    lines = [json.loads(line) for line in (tmp_path / "episode_000" / "trace.jsonl").read_text().splitlines()]
    assert (recorded["steps"], recorded["reward"]) == (evaluated["steps"], evaluated["reward"])
    moves = {(r["action"]["element"], r["action"]["kind"]) for r in lines}
    assert len(lines) == evaluated["steps"] and len(moves) > 1  # the untrained net's no-op is not repeated
