"""A page that replaces the built-ins the driver and the runtime use changes no observation or reward."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from browser_env.env import WebEnv
from browser_env.forms import form_task
from trainers.evaluation.rollout import OraclePolicy, run_episodes

pytestmark = pytest.mark.browser

PAGES = Path(__file__).parent / "pages"
EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "forms"


def _trace(env, seed: int) -> list:
    """Observations, rewards and ends of one oracle episode, and a snapshot of its first page."""
    obs, info = env.reset(seed=seed)
    out = [_plain(obs), info["goal"], info["satisfied"], env.snapshot_html()]
    done = False
    while not done:
        obs, r, term, trunc, info = env.step(env.oracle_action())
        out.append((_plain(obs), r, term, trunc, info["success"], info["satisfied"]))
        done = term or trunc
    return out


def _plain(obs: dict) -> list:
    return [{k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in e.items()} for e in obs["elements"]]


@pytest.mark.parametrize("page", ["tampered-json.html", "tampered-globals.html"])
def test_overridden_globals_change_nothing(make_fixture_env, page):
    plain, tampered = make_fixture_env("globals.html"), make_fixture_env(page)
    for seed in range(3):
        want, got = _trace(plain, seed), _trace(tampered, seed)
        assert got[0] == want[0] and got[1:3] == want[1:3]
        if page == "tampered-globals.html":  # the same live DOM
            assert got[3].replace('<script src="tamper-globals.js"></script>', "") == want[3]
        assert got[4:] == want[4:]
        assert got[-1][1] > 0 and got[-1][4]  # the oracle's episode ends in success
    # window.__qweb cannot be replaced.
    assert tampered.page.evaluate("() => window.__qweb.call === undefined || typeof window.__qweb.call") == "function"


def test_user_form_with_overridden_globals_is_solved(tmp_path):
    html = (EXAMPLES / "contact.html").read_text()
    # The tampering runs in the page's head, before the form exists and before any episode.
    html = html.replace("</head>", '<script src="tamper-globals.js"></script></head>', 1)
    (tmp_path / "contact.html").write_text(html)
    shutil.copy(PAGES / "tamper-globals.js", tmp_path / "tamper-globals.js")
    shutil.copy(EXAMPLES / "contact.json", tmp_path / "contact.json")
    env = WebEnv(form_task(tmp_path / "contact.html", tmp_path / "contact.json"))
    try:
        result = run_episodes(env, OraclePolicy(), 3, seed=0)
        assert result["success_rate"] == 1.0, json.dumps(result["per_episode"])
    finally:
        env.close()
