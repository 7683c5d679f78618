"""Several pages stepped together in one browser, as a gymnasium vector env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from browser_env.vector import WebVectorEnv

pytestmark = pytest.mark.browser


def test_make_vec_steps_pages_together_and_autoresets():
    venv = gym.make_vec("qweb/login-user-v0", num_envs=3, vectorization_mode="vector_entry_point")
    try:
        obs, info = venv.reset(seed=10)
        assert len(obs["elements"]) == 3 and info["seed"].tolist() == [10, 11, 12]
        users = [dict((f["key"], f["value"]) for f in fields)["username"] for fields in obs["fields"]]
        assert len(set(users)) > 1  # different seeds, different episodes
        wins, ended = 0, 0
        for _ in range(3 * 4):
            acts = [a or {"element": 0, "kind": 0, "field": 0} for a in venv.oracle_actions()]
            obs, rewards, term, trunc, info = venv.step(acts)
            wins += int((rewards == 1.0).sum())
            ended += int((term | trunc).sum())
        assert wins == ended >= 6  # every finished episode was the oracle's success
    finally:
        venv.close()


def test_vector_matches_single_envs_on_the_same_seeds():
    from browser_env.env import WebEnv

    venv = WebVectorEnv("enter-text", 2)
    single = WebEnv("enter-text")
    try:
        vobs, _ = venv.reset(seed=[5, 6])
        sobs, _ = single.reset(seed=6)
        assert vobs["fields"][1] == sobs["fields"]
        assert [e["ref"] for e in vobs["elements"][1]] == [e["ref"] for e in sobs["elements"]]
        act = {"element": np.array([1, 1]), "kind": np.array([1, 1]), "field": np.array([0, 0])}
        vobs, vr, *_ = venv.step(act)
        sobs, sr, *_ = single.step({"element": 1, "kind": 1, "field": 0})
        assert vr[1] == sr and vobs["elements"][1][1]["value"] == sobs["elements"][1]["value"] != ""
    finally:
        venv.close()
        single.close()


def test_reset_mask_resets_only_the_marked_pages_and_replaces_their_autoreset():
    venv = WebVectorEnv("click-test", 2)
    try:
        venv.reset(seed=[5, 6])
        _, rewards, term, _, _ = venv.step(venv.oracle_actions())
        assert term.all() and venv.resetting().all()  # both would autoreset on the next step
        obs, info = venv.reset(seed=[9, None], options={"reset_mask": np.array([True, False])})
        assert info["seed"][0] == 9 and info["_seed"].tolist() == [True, False]
        assert venv.resetting().tolist() == [False, True]
        _, rewards, term, _, info = venv.step([venv.oracle_actions()[0], {"element": 0, "kind": 0, "field": 0}])
        assert rewards.tolist() == [1.0, 0.0] and term.tolist() == [True, False]  # a real step, then an autoreset
        with pytest.raises(ValueError, match="reset_mask"):
            venv.reset(options={"reset_mask": np.zeros(2, dtype=bool)})
    finally:
        venv.close()
