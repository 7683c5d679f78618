"""The training loop on the browser-free fake task: learning, metrics, resume."""

from __future__ import annotations

import dataclasses
import json
import shutil

import gymnasium
import pytest
import torch

from agent import QWebConfig
from trainers.checkpoint import CheckpointError, load_checkpoint, load_policy
from trainers.config import CurriculumConfig, DQNConfig, RewardConfig
from trainers.dqn import Trainer
from trainers.experiment import best_checkpoint
from trainers.metrics import read_metrics
from trainers.rollout import RandomPolicy, run_episodes
from trainers.seeding import EVAL_SEED_BASE

MODEL = QWebConfig(vocab_size=200, embedding_dim=16, hidden_dim=32)
DQN = DQNConfig(learning_starts=50, eval_interval=100, eval_episodes=10, checkpoint_interval=100, log_interval=20, seed=0)


def trainer(out, steps, dqn=DQN, resume=False, curriculum=None, reward=None):
    return Trainer("fake-form", MODEL, dqn, reward or RewardConfig(), curriculum or CurriculumConfig(),
                   total_steps=steps, out_dir=out, resume=resume, progress=False)


@pytest.mark.slow
def test_learns_far_beyond_random(tmp_path):
    result = trainer(tmp_path, 800, dqn=DQN).run()
    env = gymnasium.make("qweb/fake-form-v0")
    random_rate = run_episodes(env, RandomPolicy(), 50, EVAL_SEED_BASE)["success_rate"]
    assert random_rate < 0.2
    assert result.eval["success_rate"] >= random_rate + 0.5  # measured: 1.0 with seeds 0, 1 and 2
    lines = read_metrics(tmp_path / "metrics.jsonl")
    keys = set().union(*lines)
    assert {"rollout/success_rate", "rollout/ep_reward", "losses/td_loss", "time/env_seconds",
            "time/update_seconds", "time/encode_seconds", "eval/success_rate", "curriculum/p"} <= keys
    assert (tmp_path / "learning_curve.png").read_bytes()[:4] == b"\x89PNG"


def test_resume_continues_counters_and_matches_an_uninterrupted_run(tmp_path, monkeypatch):
    snap = tmp_path / "snapshot"
    real_save = Trainer.save

    def save_and_snapshot(self):
        real_save(self)
        if not snap.exists():  # the first periodic checkpoint: keep the folder as it was then
            shutil.copytree(self.out, snap)

    monkeypatch.setattr(Trainer, "save", save_and_snapshot)
    full = trainer(tmp_path / "full", 260)
    full.run()
    monkeypatch.setattr(Trainer, "save", real_save)
    first = load_checkpoint(snap / "checkpoint.pt").counters
    assert 100 <= first["global_step"] < 260 and first["episodes"] > 0
    resumed = trainer(snap, 260, resume=True)
    assert (resumed.global_step, resumed.episodes, resumed.updates) == (
        first["global_step"], first["episodes"], first["updates"])
    resumed.run()
    assert (resumed.global_step, resumed.episodes, resumed.updates) == (full.global_step, full.episodes, full.updates)
    for (name, a), b in zip(full.model.state_dict().items(), resumed.model.state_dict().values(), strict=True):
        assert torch.equal(a, b), name  # same RNG states, buffer, optimizer: the same run
    steps = [line["global_step"] for line in read_metrics(snap / "metrics.jsonl") if "rollout/episodes" in line]
    assert steps == sorted(set(steps))  # no line logged twice across the resume


def test_resume_refuses_changed_configs(tmp_path):
    trainer(tmp_path, 60).run()
    with pytest.raises(CheckpointError, match="learning_rate"):
        trainer(tmp_path, 120, dqn=DQNConfig(**{**DQN.__dict__, "learning_rate": 0.5}), resume=True)
    with pytest.raises(CheckpointError, match="augment"):
        trainer(tmp_path, 120, reward=RewardConfig(augment=True), resume=True)


def test_resume_refuses_a_replay_from_another_save(tmp_path):
    trainer(tmp_path, 60).run()
    old = (tmp_path / "replay.pt").read_bytes()
    trainer(tmp_path, 90, resume=True).run()
    (tmp_path / "replay.pt").write_bytes(old)
    with pytest.raises(CheckpointError, match="does not belong"):
        trainer(tmp_path, 120, resume=True)


@pytest.mark.parametrize("kind", ["warm-start", "goal-sim"])
def test_curricula_and_augmented_reward_run(tmp_path, kind):
    cur = CurriculumConfig(kind=kind, decay_steps=80)
    trainer(tmp_path, 120, curriculum=cur, reward=RewardConfig(augment=True)).run()
    lines = [line for line in read_metrics(tmp_path / "metrics.jsonl") if "rollout/episodes" in line]
    key = "curriculum/p" if kind == "warm-start" else "curriculum/k_frac"
    levels = [line[key] for line in lines]
    assert levels[0] > 0 and levels[-1] == (0.0 if kind == "warm-start" else 1.0)
    summary = json.loads(json.dumps(lines[-1]))
    assert summary["replay/size"] == 120


def test_resuming_to_more_steps_keeps_the_exploration_schedule(tmp_path):
    dqn = dataclasses.replace(DQN, exploration_fraction=0.5, eval_interval=0)
    trainer(tmp_path, 120, dqn=dqn).run()  # epsilon decays over steps 0..60, then holds
    resumed = trainer(tmp_path, 300, dqn=dqn, resume=True)
    assert resumed.schedule_steps == 120  # not 300: that would raise epsilon back to ~0.6 at step 120
    resumed.run()
    late = [m["rollout/exploration_eps"] for m in read_metrics(tmp_path / "metrics.jsonl")
            if m.get("rollout/exploration_eps") is not None and m["global_step"] > 120]
    assert late and max(late) == pytest.approx(dqn.exploration_final_eps)
    assert load_checkpoint(tmp_path / "checkpoint.pt").extra["schedule_steps"] == 120


def test_resume_may_change_a_learning_rate_decay_only_where_it_keeps_the_past(tmp_path):
    dqn = dataclasses.replace(DQN, eval_interval=0)
    trainer(tmp_path, 120, dqn=dqn).run()
    decayed = dataclasses.replace(dqn, final_learning_rate=1e-4, lr_decay_start=120)
    resumed = trainer(tmp_path, 200, dqn=decayed, resume=True)
    resumed.run()
    rates = {m["global_step"]: m["train/learning_rate"] for m in read_metrics(tmp_path / "metrics.jsonl")
             if "train/learning_rate" in m}
    assert rates[100] == rates[120] == dqn.learning_rate
    assert rates[120] > rates[160] > rates[200] == pytest.approx(1e-4, rel=0.02)
    assert load_checkpoint(tmp_path / "checkpoint.pt").configs["dqn"]["final_learning_rate"] == 1e-4
    # a decay that would have acted before the checkpoint's step is another run: refused
    with pytest.raises(CheckpointError, match="final_learning_rate"):
        trainer(tmp_path, 300, dqn=dataclasses.replace(decayed, final_learning_rate=1e-5), resume=True)
    with pytest.raises(CheckpointError, match="lr_decay_start"):
        trainer(tmp_path, 300, dqn=dataclasses.replace(decayed, lr_decay_start=150), resume=True)
    # the same flags to more steps would stretch the decay that ran until --steps 200
    with pytest.raises(CheckpointError, match="--lr-decay-steps 80"):
        trainer(tmp_path, 300, dqn=decayed, resume=True)
    # the same decay given a length holds its final rate from there on
    trainer(tmp_path, 260, dqn=dataclasses.replace(decayed, lr_decay_steps=80), resume=True).run()
    late = [m["train/learning_rate"] for m in read_metrics(tmp_path / "metrics.jsonl")
            if m["global_step"] > 200 and "train/learning_rate" in m]
    assert late and all(r == pytest.approx(1e-4) for r in late)
    # corners after the checkpoint lead the held rate on to a second one
    corners = dataclasses.replace(decayed, lr_decay_steps=80, lr_corners="260:0.0001,300:0.00001")
    trainer(tmp_path, 320, dqn=corners, resume=True).run()
    rates = {m["global_step"]: m["train/learning_rate"] for m in read_metrics(tmp_path / "metrics.jsonl")
             if "train/learning_rate" in m}
    assert rates[260] == pytest.approx(1e-4) and rates[280] == pytest.approx(5.5e-5)
    assert rates[320] == pytest.approx(1e-5)


def test_resume_may_add_a_curriculum_mix_that_starts_after_the_checkpoint(tmp_path):
    dqn = dataclasses.replace(DQN, eval_interval=0)
    cur = CurriculumConfig(kind="warm-start", decay_steps=60)
    trainer(tmp_path, 120, dqn=dqn, curriculum=cur).run()
    mixed = dataclasses.replace(cur, mix_share=1.0, mix_start=120)
    with pytest.raises(CheckpointError, match="mix_share"):  # it would have acted on steps 60-120
        trainer(tmp_path, 200, dqn=dqn, curriculum=dataclasses.replace(mixed, mix_start=0), resume=True)
    trainer(tmp_path, 200, dqn=dqn, curriculum=mixed, resume=True).run()
    levels = {m["global_step"]: m["curriculum/p"] for m in read_metrics(tmp_path / "metrics.jsonl")
              if "curriculum/p" in m}
    assert all(p == 0 for s, p in levels.items() if 60 < s <= 120)
    assert all(p > 0 for s, p in levels.items() if s > 140)  # every episode keeps the curriculum
    assert load_checkpoint(tmp_path / "checkpoint.pt").configs["curriculum"]["mix_share"] == 1.0


def test_best_checkpoint_holds_the_best_evaluation_and_survives_resume(tmp_path):
    trainer(tmp_path, 260).run()
    evals = [(m["eval/success_rate"], m["eval/mean_reward"], m["global_step"])
             for m in read_metrics(tmp_path / "metrics.jsonl") if "eval/success_rate" in m]
    assert len(evals) >= 3
    top = max(score[:2] for score in evals)
    chosen_step = max(step for *score, step in evals if tuple(score) == top)  # ties go to the later one
    best = load_checkpoint(tmp_path / "best.pt")
    assert tuple(best.extra["best_score"]) == top
    assert best.counters["global_step"] == chosen_step
    assert best_checkpoint(tmp_path) == (tmp_path / "best.pt", chosen_step)  # what the benchmarks test
    assert best_checkpoint(tmp_path / "nowhere") is None
    policy = load_policy(tmp_path / "best.pt")  # a policy like any checkpoint
    assert policy.counters["global_step"] == chosen_step
    resumed = trainer(tmp_path, 300, resume=True)
    assert resumed.best_score == top  # from best.pt, which can be newer than checkpoint.pt
    resumed.last_eval = {"success_rate": top[0] - 0.1, "mean_reward": top[1]}
    assert not resumed.keep_best()  # a worse evaluation leaves best.pt alone
    assert load_checkpoint(tmp_path / "best.pt").counters["global_step"] == chosen_step


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """A short run's folder (checkpoint.pt, replay.pt and best.pt), made once; tests copy it."""
    out = tmp_path_factory.mktemp("finished") / "run"
    trainer(out, 60).run()
    return out


@pytest.mark.parametrize("name", ["checkpoint.pt", "replay.pt", "best.pt"])
def test_a_flipped_bit_in_any_run_file_stops_the_resume(tmp_path, finished_run, flip_tensor_bit, name):
    out = tmp_path / "run"
    shutil.copytree(finished_run, out)
    trainer(out, 120, resume=True)  # intact: resumes
    flip_tensor_bit(out / name)
    with pytest.raises(CheckpointError, match=f"corrupt .*{name}|{name}.*corrupt") as info:
        trainer(out, 120, resume=True)
    assert "\n" not in str(info.value)


def test_init_from_starts_a_new_run_with_the_saved_weights_and_added_inputs_at_zero(tmp_path, fake_obs):
    # A shallow run grows a pooled context and the acted flag: at step 0 it is the same policy.
    from agent import QWeb, Vocabulary, collate, encode_observation
    from trainers.checkpoint import grown_state

    shallow = dataclasses.replace(MODEL, shallow=True)
    Trainer("fake-form", shallow, DQN, RewardConfig(), CurriculumConfig(), total_steps=120,
            out_dir=tmp_path / "a", progress=False).run()
    saved = load_checkpoint(tmp_path / "a" / "checkpoint.pt")
    grown = dataclasses.replace(shallow, shallow_context=4, acted_flag=True)
    new = Trainer("fake-form", grown, DQN, RewardConfig(), CurriculumConfig(), total_steps=60,
                  out_dir=tmp_path / "b", progress=False, init_from=tmp_path / "a" / "checkpoint.pt")
    assert new.global_step == 0 and len(new.rb) == 0 and new.vocab.to_dict() == saved.vocab
    old = load_policy(tmp_path / "a" / "checkpoint.pt")
    obs = [fake_obs(s) for s in range(3)]
    for o in obs:
        o["elements"] = tuple({**e, "acted": 1} for e in o["elements"])  # weight 0 at the start: no effect
    vocab = Vocabulary.from_dict(saved.vocab)
    with torch.no_grad():
        q_old = old.model(collate([encode_observation(o, vocab, shallow, grow=False) for o in obs]))
        q_new = new.model(collate([encode_observation(o, vocab, grown, grow=False) for o in obs]))
    assert torch.allclose(q_old.q_element, q_new.q_element, atol=1e-5)
    assert torch.allclose(q_old.q_kind, q_new.q_kind, atol=1e-5)
    new.run()
    assert load_checkpoint(tmp_path / "b" / "checkpoint.pt").extra["init_from"] == str(tmp_path / "a" / "checkpoint.pt")
    # The same command continues its run; another --init-from for it is refused.
    again = Trainer("fake-form", grown, DQN, RewardConfig(), CurriculumConfig(), total_steps=90, out_dir=tmp_path / "b",
                    resume=True, progress=False, init_from=tmp_path / "a" / "checkpoint.pt")
    assert again.global_step == 60 and len(again.rb) > 0
    with pytest.raises(CheckpointError, match="the run in .* started from .*a/checkpoint.pt"):
        Trainer("fake-form", grown, DQN, RewardConfig(), CurriculumConfig(), total_steps=90, out_dir=tmp_path / "b",
                resume=True, progress=False, init_from=tmp_path / "other.pt")
    # A network without a part the checkpoint has, or with other sizes, is refused by name.
    with pytest.raises(CheckpointError, match="this network has no gate_u, gate_v, shallow_element_fc.bias"):
        grown_state(QWeb(MODEL).state_dict(), saved.model, "a")
    wide = dataclasses.replace(shallow, hidden_dim=64)
    with pytest.raises(CheckpointError, match=r"field_fc.weight is \(32, 32\) there and \(64, 32\) here"):
        Trainer("fake-form", wide, DQN, RewardConfig(), CurriculumConfig(), total_steps=1, out_dir=tmp_path / "d",
                progress=False, init_from=tmp_path / "a" / "checkpoint.pt")
