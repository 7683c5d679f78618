"""Checkpoints: round trip, and every way a file is refused."""

from __future__ import annotations

import dataclasses
import pickle

import pytest
import torch

from agent import QWeb, QWebConfig, Vocabulary, collate, encode_observation
from trainers.evaluation.policy import make_checkpoint_policy
from trainers.run.checkpoint import (
    Checkpoint,
    CheckpointError,
    check_compatible,
    load_checkpoint,
    load_policy,
    save_checkpoint,
)
from trainers.run.config import DQNConfig

CFG = QWebConfig(vocab_size=200, embedding_dim=8, hidden_dim=16)


def make(tmp_path, fake_obs, cfg=CFG, saved_model_config=None):
    torch.manual_seed(0)
    vocab = Vocabulary(cfg.vocab_size)
    batch = collate([encode_observation(fake_obs(s), vocab, cfg) for s in range(4)])
    model = QWeb(cfg)
    opt = torch.optim.Adam(model.parameters())
    ckpt = Checkpoint(
        task="fake-form", model=model.state_dict(), target=model.state_dict(), optimizer=opt.state_dict(),
        vocab=vocab.to_dict(), counters={"global_step": 5, "episodes": 2},
        configs={"model": dataclasses.asdict(saved_model_config or cfg), "dqn": dataclasses.asdict(DQNConfig())},
    )
    path = tmp_path / "checkpoint.pt"
    save_checkpoint(path, ckpt)
    return path, model, batch


def test_round_trip_gives_identical_q_values(tmp_path, fake_obs):
    path, model, batch = make(tmp_path, fake_obs)
    model.eval()
    loaded = load_policy(path)
    with torch.no_grad():
        a, b = model(batch), loaded.model(batch)
    for name in ("q_element", "q_kind", "q_field"):
        assert torch.equal(getattr(a, name), getattr(b, name))
    assert loaded.task == "fake-form" and loaded.counters == {"global_step": 5, "episodes": 2}
    assert loaded.config == CFG
    assert not (tmp_path / "checkpoint.pt.tmp").exists()  # written atomically


@pytest.mark.parametrize("interrupt", [KeyboardInterrupt, OSError])
def test_a_save_interrupted_mid_write_leaves_the_old_checkpoint_and_no_temp_file(tmp_path, fake_obs, monkeypatch,
                                                                                interrupt):
    """Ctrl-C or a full disk half-way through writing: the checkpoint there before still loads, unchanged."""
    from trainers.run import integrity

    path, _, _ = make(tmp_path, fake_obs)
    before = path.read_bytes()
    real_save = torch.save

    def half_then_fail(obj, f):  # writes a real partial archive, then stops
        real_save(obj, f)
        with open(f, "r+b") as fh:
            fh.truncate(len(before) // 2)
        raise interrupt("stopped mid-write")

    monkeypatch.setattr(integrity.torch, "save", half_then_fail)
    newer = dataclasses.replace(load_checkpoint(path), counters={"global_step": 99, "episodes": 9})
    with pytest.raises(interrupt):
        save_checkpoint(path, newer)
    assert path.read_bytes() == before
    assert load_checkpoint(path).counters == {"global_step": 5, "episodes": 2}
    assert list(tmp_path.iterdir()) == [path]  # the half-written temp file went too


def test_checkpoint_policy_acts(tmp_path, fake_obs):
    path, _, _ = make(tmp_path, fake_obs)
    policy = make_checkpoint_policy(path)
    obs = fake_obs(1)
    action = policy.act(None, obs, {})
    assert set(action) == {"element", "kind", "field"} and 0 <= action["element"] < len(obs["elements"])
    assert action == policy.act(None, obs, {})  # greedy: deterministic


@pytest.mark.parametrize("cut", [0.5, 0.9, 0.1])
def test_truncated_file_is_refused(tmp_path, fake_obs, cut):
    path, _, _ = make(tmp_path, fake_obs)
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * cut)])
    with pytest.raises(CheckpointError, match="corrupt or truncated"):
        load_checkpoint(path)


def test_garbage_and_missing_files_are_refused(tmp_path):
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint at all" * 10)
    with pytest.raises(CheckpointError, match="corrupt"):
        load_checkpoint(tmp_path / "junk.pt")
    with pytest.raises(CheckpointError, match="no checkpoint"):
        load_checkpoint(tmp_path / "absent.pt")
    torch.save({"format": "qweb-checkpoint", "version": 999}, tmp_path / "future.pt")
    with pytest.raises(CheckpointError, match="version 999"):
        load_checkpoint(tmp_path / "future.pt")
    torch.save({"weights": torch.zeros(2)}, tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match="not a qweb checkpoint"):
        load_checkpoint(tmp_path / "other.pt")


UNPICKLED = []


def _side_effect() -> dict:
    UNPICKLED.append(True)
    return {"format": "qweb-checkpoint"}


class Payload:
    def __reduce__(self):
        return (_side_effect, ())


@pytest.mark.parametrize("writer", ["torch", "pickle"])
def test_arbitrary_objects_are_never_unpickled(tmp_path, writer):
    path = tmp_path / "evil.pt"
    if writer == "torch":
        torch.save({"format": "qweb-checkpoint", "model": Payload()}, path)
    else:
        path.write_bytes(pickle.dumps(Payload()))
    with pytest.raises(CheckpointError, match="refusing to unpickle|corrupt"):
        load_checkpoint(path)
    assert UNPICKLED == []


def test_weights_not_matching_the_config_are_refused(tmp_path, fake_obs):
    path, _, _ = make(tmp_path, fake_obs, saved_model_config=dataclasses.replace(CFG, hidden_dim=32))
    with pytest.raises(CheckpointError, match="weights do not match"):
        load_policy(path)


def test_config_task_and_vocabulary_mismatches_are_refused(tmp_path, fake_obs):
    path, _, _ = make(tmp_path, fake_obs)
    ckpt = load_checkpoint(path)
    check_compatible(ckpt, task="fake-form", configs={"dqn": dataclasses.asdict(DQNConfig())}, vocab=ckpt.vocab)
    with pytest.raises(CheckpointError, match="dqn config mismatch: learning_rate"):
        check_compatible(ckpt, configs={"dqn": dataclasses.asdict(DQNConfig(learning_rate=0.5))})
    with pytest.raises(CheckpointError, match="task"):
        check_compatible(ckpt, task="enter-text")
    other = Vocabulary(200)
    other.ids(["zebra"], grow=True)
    with pytest.raises(CheckpointError, match="vocabulary mismatch"):
        check_compatible(ckpt, vocab=other.to_dict())
    assert issubclass(CheckpointError, ValueError)


def test_a_flipped_bit_in_a_tensor_is_refused(tmp_path, fake_obs, flip_tensor_bit):
    path, _, _ = make(tmp_path, fake_obs)
    load_policy(path)  # intact: loads
    member = flip_tensor_bit(path)
    for load in (load_checkpoint, load_policy, make_checkpoint_policy):
        with pytest.raises(CheckpointError, match="corrupt checkpoint") as info:
            load(path)
        assert str(path) in str(info.value) and member in str(info.value) and "\n" not in str(info.value)


def test_changed_weights_under_valid_crcs_fail_the_digest(tmp_path, fake_obs):
    # What an edit (or a tool that rewrites the zip) does: every CRC is right, the weights are not.
    path, _, _ = make(tmp_path, fake_obs)
    payload = torch.load(path, weights_only=True)
    assert len(payload["digest"]) == 64
    payload["model"]["embedding.weight"][3, 0] += 1e-3
    torch.save(payload, path)
    with pytest.raises(CheckpointError, match="do not match the digest"):
        load_checkpoint(path)
    path, _, _ = make(tmp_path, fake_obs)
    payload = torch.load(path, weights_only=True)
    payload["counters"]["global_step"] = 6  # a plain value is covered as well
    torch.save(payload, path)
    with pytest.raises(CheckpointError, match="do not match the digest"):
        load_checkpoint(path)


def test_a_checkpoint_without_digest_still_loads_by_its_crcs(tmp_path, fake_obs, flip_tensor_bit):
    path, _, _ = make(tmp_path, fake_obs)
    payload = torch.load(path, weights_only=True)
    del payload["digest"]  # as written before digests existed
    torch.save(payload, path)
    assert load_checkpoint(path).counters == {"global_step": 5, "episodes": 2}
    flip_tensor_bit(path)
    with pytest.raises(CheckpointError, match="fails its CRC check"):
        load_checkpoint(path)


@pytest.mark.parametrize("field, value", [("vocab_size", 10**13), ("vocab_size", 10**7), ("embedding_dim", 10**9),
                                          ("hidden_dim", 2 * 10**6), ("max_fields", 10**8), ("attr_tokens", 10**8)])
def test_a_crafted_model_size_is_refused_before_anything_is_built(tmp_path, fake_obs, monkeypatch, field, value):
    path, _, _ = make(tmp_path, fake_obs, saved_model_config=CFG)
    ckpt = load_checkpoint(path)
    ckpt.configs["model"][field] = value  # saved through save_checkpoint: the digest is right
    save_checkpoint(path, ckpt)

    def no_network(*args, **kwargs):
        raise AssertionError("a network was built from the crafted config")

    monkeypatch.setattr(QWeb, "__init__", no_network)
    with pytest.raises(CheckpointError, match=f"{field} must be"):
        load_policy(path)


@pytest.mark.parametrize("kwargs", [{"vocab_size": 10**13}, {"vocab_size": 1}, {"embedding_dim": 0},
                                    {"vocab_size": 1_000_000, "embedding_dim": 1024}, {"vocab_size": 2.5e4},
                                    {"shallow_context": 10**6}, {"min_word_count": 0}])
def test_model_config_refuses_sizes_out_of_range(kwargs):
    with pytest.raises(ValueError, match="must be"):
        QWebConfig(**kwargs)


def test_a_crafted_inet_size_is_refused_before_anything_is_built(tmp_path, monkeypatch):
    from agent.inet import INETConfig
    from trainers.meta.inet_trainer import load_inet

    path = tmp_path / "inet.pt"
    save_checkpoint(path, Checkpoint(task="t", model={}, target={}, optimizer={}, vocab=Vocabulary(10).to_dict(),
                                     configs={"model": dataclasses.asdict(INETConfig(vocab_size=10**13))},
                                     counters={"global_step": 1}, extra={"kind": "inet"}))

    def no_network(*args, **kwargs):
        raise AssertionError("a network was built from the crafted config")

    monkeypatch.setattr(QWeb, "__init__", no_network)
    with pytest.raises(CheckpointError, match="vocab_size must be"):
        load_inet(path)
