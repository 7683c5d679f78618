"""``qweb export`` and ``pretrained:NAME``: a small evaluation-only policy that acts as its checkpoint does."""

from __future__ import annotations

import subprocess
import sys

import gymnasium
import pytest
import torch

from agent import collate, encode_observation
from tests.trainers.test_dqn_loop import DQN, trainer
from trainers.run.checkpoint import load_checkpoint, load_policy
from trainers.run.export import export_policy


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    trainer(out, 300, dqn=DQN).run()
    return out / "checkpoint.pt"


def _q_values(path, observations):
    p = load_policy(path)
    batch = collate([encode_observation(o, p.vocab, p.config, grow=False) for o in observations])
    with torch.no_grad():
        return p.model(batch)


def _observations(n=12):
    env = gymnasium.make("qweb/fake-form-v0")
    return [env.reset(seed=1000 + i)[0] for i in range(n)]


def test_full_precision_export_gives_the_same_q_values_and_is_smaller(trained, tmp_path):
    small = tmp_path / "policy.pt"
    info = export_policy(trained, small, half=False)
    ckpt = load_checkpoint(small)
    assert ckpt.target == {} and ckpt.optimizer == {} and ckpt.vocab["pending"] == {}
    assert ckpt.model["embedding.weight"].shape[0] == info["words"] == len(load_checkpoint(trained).vocab["words"])
    assert info["bytes"] < info["source_bytes"] / 4
    obs = _observations()
    full, cut = _q_values(trained, obs), _q_values(small, obs)
    for name in ("q_element", "q_kind", "q_field"):
        assert torch.equal(getattr(full, name), getattr(cut, name)), name


def test_half_precision_export_keeps_the_greedy_elements(trained, tmp_path):
    half = tmp_path / "half.pt"
    info = export_policy(trained, half, half=True)
    assert load_checkpoint(half).model["embedding.weight"].dtype == torch.float16
    obs = _observations()
    full, cut = _q_values(trained, obs), _q_values(half, obs)
    assert torch.allclose(full.q_element, cut.q_element, atol=2e-2)
    assert (full.q_element.argmax(-1) == cut.q_element.argmax(-1)).float().mean() >= 0.9
    assert info["bytes"] < export_policy(trained, tmp_path / "f.pt", half=False)["bytes"]


def qweb(*args):
    return subprocess.run([sys.executable, "-m", "trainers.cli.main", *args], capture_output=True, text=True, timeout=300)


def test_export_command_and_unknown_pretrained_names(trained, tmp_path):
    out = tmp_path / "p.pt"
    r = qweb("export", "--policy", str(trained), "--out", str(out))
    assert r.returncode == 0 and "half precision" in r.stdout and out.exists(), r.stderr
    again = qweb("export", "--policy", str(trained), "--out", str(out))
    assert again.returncode == 2 and "--overwrite" in again.stderr and again.stderr.count("\n") == 1
    unknown = qweb("eval", "--task", "click-test", "--policy", "pretrained:no-such", "--episodes", "1")
    assert unknown.returncode == 2 and "no shipped policy 'no-such'" in unknown.stderr and unknown.stderr.count("\n") == 1
