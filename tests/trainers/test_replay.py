"""Replay buffer: sampling and the pickle-free save / restore round trip."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest
import torch

from agent import EncodedObs, QWebConfig, Vocabulary, encode_observation
from trainers.dqn.replay import ReplayBuffer, ReplayFormatError, pack_records, unpack_records


def encoded(fake_obs, seeds):
    vocab, cfg = Vocabulary(100), QWebConfig(vocab_size=100)
    return [encode_observation(fake_obs(s), vocab, cfg) for s in seeds]


def assert_same_obs(a: EncodedObs, b: EncodedObs) -> None:
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, torch.Tensor):
            assert x.dtype == y.dtype and torch.equal(x, y), f.name
        else:
            assert x == y, f.name


def fill(rb: ReplayBuffer, obs: list, n: int) -> None:
    for t in range(n):
        rb.add(obs[t % len(obs)], (t % 3, t % 2, 0), -0.1 * t, obs[(t + 1) % len(obs)], t % 4 == 3)


@pytest.mark.parametrize("n", [3, 7, 12])  # partly full, full exactly, wrapped around
def test_save_restore_round_trip(tmp_path, fake_obs, n):
    obs = encoded(fake_obs, range(5))
    rb = ReplayBuffer(7, seed=3)
    fill(rb, obs, n)
    rb.sample(4)  # advance the sampling generator: its state must travel too
    rb.save(tmp_path / "replay.pt")
    back = ReplayBuffer(7, seed=99)
    back.load(tmp_path / "replay.pt", EncodedObs)
    assert (back.pos, back.full, len(back)) == (rb.pos, rb.full, len(rb))
    for i in range(len(rb)):
        assert_same_obs(back.obs[i], rb.obs[i])
        assert_same_obs(back.next_obs[i], rb.next_obs[i])
    a, b = rb.sample(16), back.sample(16)
    assert torch.equal(a.actions, b.actions) and torch.equal(a.rewards, b.rewards) and torch.equal(a.dones, b.dones)
    for x, y in zip(a.obs, b.obs, strict=True):
        assert_same_obs(x, y)


def test_shared_observations_are_stored_once(tmp_path, fake_obs):
    obs = encoded(fake_obs, range(4))
    rb = ReplayBuffer(10)
    for t in range(3):  # a chain: next_obs of t is obs of t+1
        rb.add(obs[t], (0, 0, 0), 0.0, obs[t + 1], False)
    state = rb.state_dict()
    assert state["tensors"]["obs/parent.present"].numel() == 4
    back = ReplayBuffer(10)
    back.load_state_dict(state, EncodedObs)
    assert back.next_obs[0] is back.obs[1]


def test_file_holds_only_tensors_and_plain_data(tmp_path, fake_obs):
    rb = ReplayBuffer(4)
    fill(rb, encoded(fake_obs, range(2)), 4)
    rb.save(tmp_path / "r.pt")
    torch.load(tmp_path / "r.pt", weights_only=True)  # the restricted unpickler accepts it


def test_bad_files_are_refused(tmp_path, fake_obs):
    rb = ReplayBuffer(4)
    fill(rb, encoded(fake_obs, range(2)), 4)
    rb.save(tmp_path / "r.pt")
    data = (tmp_path / "r.pt").read_bytes()
    (tmp_path / "cut.pt").write_bytes(data[: len(data) // 2])
    with pytest.raises(ReplayFormatError, match="cannot read"):
        ReplayBuffer(4).load(tmp_path / "cut.pt", EncodedObs)
    with pytest.raises(ReplayFormatError, match="capacity"):
        ReplayBuffer(5).load(tmp_path / "r.pt", EncodedObs)
    torch.save({"format": "something-else"}, tmp_path / "other.pt")
    with pytest.raises(ReplayFormatError, match="not a qweb replay"):
        ReplayBuffer(4).load(tmp_path / "other.pt", EncodedObs)
    (tmp_path / "pickled.pt").write_bytes(pickle.dumps(ReplayBuffer(4)))
    with pytest.raises(ReplayFormatError):
        ReplayBuffer(4).load(tmp_path / "pickled.pt", EncodedObs)


@dataclasses.dataclass
class Record:
    a: torch.Tensor | None
    b: np.ndarray
    names: tuple[str, ...]
    n: int


def test_pack_records_handles_none_numpy_and_tuples():
    recs = [Record(torch.arange(6).reshape(2, 3), np.ones((1, 2), np.float32), ("x", "y"), 1),
            Record(None, np.zeros((3, 2), np.float32), (), 2),
            Record(torch.zeros(0, 3, dtype=torch.int64), np.ones((0, 2), np.float32), ("z",), 3)]
    tensors, meta = pack_records(recs)
    back = unpack_records(Record, tensors, meta)
    assert back[1].a is None and back[1].names == () and back[2].n == 3
    assert torch.equal(back[0].a, recs[0].a) and back[2].a.shape == (0, 3)
    assert isinstance(back[0].b, np.ndarray) and np.array_equal(back[1].b, recs[1].b)
    with pytest.raises(ReplayFormatError, match="expected"):
        unpack_records(EncodedObs, tensors, meta)


def test_packing_with_the_cache_matches_packing_without_it(fake_obs):
    # A replay packs its records at every checkpoint and caches each record's flattened fields;
    # after records leave and others come, the cached packing must still be the plain one.
    obs = encoded(fake_obs, range(8))
    cache: dict = {}
    for batch in (obs[:5], obs[2:8], obs[::-1]):
        cached, plain = pack_records(batch, cache), pack_records(batch)
        assert cached[1] == plain[1]
        assert cached[0].keys() == plain[0].keys()
        assert all(cached[0][k].dtype == plain[0][k].dtype and torch.equal(cached[0][k], plain[0][k]) for k in plain[0])
        assert set(cache) == {id(o) for o in batch}  # only the records of the last call are kept
    back = unpack_records(EncodedObs, *pack_records(obs[::-1], cache))
    for a, b in zip(back, obs[::-1], strict=True):
        assert_same_obs(a, b)


def test_pack_records_refuses_a_field_that_changes_dtype():
    recs = [Record(torch.zeros(2, 3), np.ones((1, 2), np.float32), (), 1),
            Record(torch.zeros(2, 3, dtype=torch.int64), np.ones((1, 2), np.float32), (), 2)]
    with pytest.raises(TypeError, match="changes dtype"):
        pack_records(recs)


def test_a_flipped_bit_or_a_changed_tensor_is_refused(tmp_path, fake_obs, flip_tensor_bit):
    obs = encoded(fake_obs, range(5))
    rb = ReplayBuffer(7, seed=3)
    fill(rb, obs, 7)
    path = tmp_path / "replay.pt"
    rb.save(path)
    ReplayBuffer(7).load(path, EncodedObs)  # intact: loads
    member = flip_tensor_bit(path)
    with pytest.raises(ReplayFormatError, match=f"corrupt replay file .*{member} fails its CRC check"):
        ReplayBuffer(7).load(path, EncodedObs)
    rb.save(path)
    state = torch.load(path, weights_only=True)
    state["tensors"]["rewards"][0] += 1.0  # every CRC right (rewritten), a stored reward wrong
    torch.save(state, path)
    with pytest.raises(ReplayFormatError, match="do not match the digest"):
        ReplayBuffer(7).load(path, EncodedObs)
