"""The training loop on the browser-free fake task: learning, metrics, resume."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil

import gymnasium
import pytest
import torch

from agent import QWebConfig
from trainers.dqn.trainer import Trainer
from trainers.evaluation.experiment import best_checkpoint
from trainers.evaluation.rollout import RandomPolicy, run_episodes
from trainers.run.checkpoint import CheckpointError, load_checkpoint, load_policy
from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig
from trainers.run.metrics import read_metrics
from trainers.run.seeding import EVAL_SEED_BASE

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
    assert result.eval["success_rate"] >= 0.95  # measured: 1.0 with seeds 0, 1 and 2; a broken learner stays near random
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
    with pytest.raises(CheckpointError, match="replay.pt was saved at step 60, checkpoint.pt at 90"):
        trainer(tmp_path, 120, resume=True)


class Killed(BaseException):
    """What a SIGKILL between two writes of a save looks like to the run folder."""


@pytest.mark.parametrize("where", ["before checkpoint.pt", "before the replay is renamed"])
def test_a_kill_between_the_writes_of_a_save_still_resumes(tmp_path, monkeypatch, where):
    import trainers.run.folder as run_folder

    trainer(tmp_path, 60).run()
    target = "save_checkpoint" if where == "before checkpoint.pt" else "os"
    real_replace = os.replace

    def killed(*args, **kwargs):
        raise Killed

    def replace_unless_replay(src, dst):
        if str(src).endswith("replay.next.pt"):  # the rename that ends a save
            raise Killed
        real_replace(src, dst)

    if target == "os":
        monkeypatch.setattr(run_folder.os, "replace", replace_unless_replay)
    else:
        monkeypatch.setattr(run_folder, "save_checkpoint", killed)
    with pytest.raises(Killed):
        trainer(tmp_path, 120, resume=True).run()
    monkeypatch.undo()
    step = load_checkpoint(tmp_path / "checkpoint.pt").counters["global_step"]
    # the save after step 100 (at the next episode end) reached checkpoint.pt, or did not
    assert step == 60 if target == "save_checkpoint" else 100 <= step < 120
    resumed = trainer(tmp_path, 120, resume=True)
    assert resumed.global_step == step and len(resumed.rb) == step
    assert not (tmp_path / "replay.next.pt").exists()
    resumed.run()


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
    assert load_checkpoint(tmp_path / "checkpoint.pt").configs["dqn"]["exploration_steps"] == 60  # saved absolute
    resumed = trainer(tmp_path, 300, dqn=dqn, resume=True)
    assert resumed.dqn.exploration_steps == 60  # not 150: that would raise epsilon back to ~0.6 at step 120
    resumed.run()
    late = [m["rollout/exploration_eps"] for m in read_metrics(tmp_path / "metrics.jsonl")
            if m.get("rollout/exploration_eps") is not None and m["global_step"] > 120]
    assert late and max(late) == pytest.approx(dqn.exploration_final_eps)


def test_a_decay_until_the_end_is_saved_with_its_length_and_held_after_it(tmp_path):
    dqn = dataclasses.replace(DQN, eval_interval=0, final_learning_rate=1e-4, lr_decay_start=60)
    trainer(tmp_path, 120, dqn=dqn).run()
    assert load_checkpoint(tmp_path / "checkpoint.pt").configs["dqn"]["lr_decay_steps"] == 60
    trainer(tmp_path, 200, dqn=dqn, resume=True).run()
    rates = {m["global_step"]: m["train/learning_rate"] for m in read_metrics(tmp_path / "metrics.jsonl")
             if "train/learning_rate" in m}
    assert rates[60] == dqn.learning_rate and rates[120] == pytest.approx(1e-4, rel=0.02)
    assert all(r == pytest.approx(1e-4) for s, r in rates.items() if s > 120)  # held, not stretched to 200
    # any other change of the schedule is another run: refused
    with pytest.raises(CheckpointError, match="lr_decay_start"):
        trainer(tmp_path, 300, dqn=dataclasses.replace(dqn, lr_decay_start=80), resume=True)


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
    from trainers.run.checkpoint import grown_state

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


@pytest.mark.parametrize("cut", [137, 163])
def test_a_run_stopped_inside_an_episode_and_resumed_is_the_uninterrupted_run(tmp_path, cut):
    dqn = dataclasses.replace(DQN, eval_interval=0, exploration_steps=200, n_steps=3, avoid_noops=True)
    trainer(tmp_path / "cut", cut, dqn=dqn).run()
    running = load_checkpoint(tmp_path / "cut" / "checkpoint.pt").extra["running"]
    assert running[0]["actions"]  # it stopped mid-episode: the episode's actions are kept for the resume
    resumed = trainer(tmp_path / "cut", 300, dqn=dqn, resume=True)
    resumed.run()
    whole = trainer(tmp_path / "whole", 300, dqn=dqn)
    whole.run()
    assert (resumed.global_step, resumed.episodes, resumed.updates) == (whole.global_step, whole.episodes, whole.updates)
    for (name, a), b in zip(whole.model.state_dict().items(), resumed.model.state_dict().values(), strict=True):
        assert torch.equal(a, b), name


@pytest.mark.parametrize("cut", [137, 163])
def test_overlapped_updates_stopped_and_resumed_are_the_uninterrupted_run(tmp_path, cut):
    """With dqn.overlap_updates the updates due at the stop are saved and applied after the resume, as if never cut."""
    dqn = dataclasses.replace(DQN, eval_interval=0, exploration_steps=200, n_steps=3, overlap_updates=True)
    trainer(tmp_path / "cut", cut, dqn=dqn).run()
    saved = load_checkpoint(tmp_path / "cut" / "checkpoint.pt")
    assert saved.extra["pending_updates"] == [[cut, dqn.learning_rate]]  # due at the stop, not yet applied
    assert saved.counters["updates"] == cut - dqn.learning_starts  # every step from learning_starts on but the last
    resumed = trainer(tmp_path / "cut", 300, dqn=dqn, resume=True)
    resumed.run()
    whole = trainer(tmp_path / "whole", 300, dqn=dqn)
    whole.run()
    assert (resumed.global_step, resumed.episodes, resumed.updates) == (whole.global_step, whole.episodes, whole.updates)
    for (name, a), b in zip(whole.model.state_dict().items(), resumed.model.state_dict().values(), strict=True):
        assert torch.equal(a, b), name


def test_overlapped_updates_are_the_same_updates_one_batch_later(tmp_path):
    """The same count of updates as without overlap, a different but reproducible run (acting one batch behind)."""
    dqn = dataclasses.replace(DQN, eval_interval=0, checkpoint_interval=0, exploration_steps=100)
    runs = {}
    for name, overlap in (("plain", False), ("overlap", True), ("again", True)):
        t = trainer(tmp_path / name, 150, dqn=dataclasses.replace(dqn, overlap_updates=overlap))
        t.run()
        runs[name] = t
    assert runs["plain"].updates == runs["overlap"].updates + 1 == 150 - dqn.learning_starts + 1  # last one pending
    a, b, c = (runs[k].model.state_dict() for k in ("plain", "overlap", "again"))
    assert any(not torch.equal(a[k], b[k]) for k in a)  # the lag is real: other weights
    assert all(torch.equal(b[k], c[k]) for k in b)  # and reproducible: the same weights again


@pytest.mark.slow
def test_overlapped_updates_learn_far_beyond_random(tmp_path):
    result = trainer(tmp_path, 800, dqn=dataclasses.replace(DQN, overlap_updates=True)).run()
    assert result.eval["success_rate"] >= 0.95  # as the plain loop does (test_learns_far_beyond_random)
