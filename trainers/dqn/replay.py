"""Replay buffer of encoded transitions that saves and restores without pickle.

Transitions are ``(EncodedObs, action row (element, kind, field), reward, next EncodedObs,
done)``. Observations are kept as the agent encoded them (small CPU tensors), so a
sampled batch only needs ``agent.collate``.

On disk (for ``--resume``) the buffer is one torch file holding only tensors and a JSON
string, read back with ``torch.load(weights_only=True)``: no object is ever unpickled.
Observations are flattened field by field (:func:`pack_records`): each tensor field of
all observations is concatenated into one 1-D tensor plus a shape table, other fields
(lists of refs, ints) go into the JSON metadata. An observation shared by two transitions
(``next_obs`` of step t is ``obs`` of step t+1) is stored once. The file carries a digest and
its CRCs are checked before it is read (``trainers.run.integrity``), as a checkpoint's are.
"""

from __future__ import annotations

import dataclasses
import json
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from trainers.run.integrity import IntegrityError, check_archive, check_digest, save_verified

REPLAY_FORMAT = "qweb-replay"
REPLAY_VERSION = 1


class ReplayFormatError(ValueError):
    """A replay file that is corrupt, of another format, or of another observation type."""


def _fields_of(obj: Any) -> dict[str, Any]:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple) and hasattr(obj, "_fields"):
        return obj._asdict()
    raise TypeError(f"cannot serialise {type(obj).__name__}: expected a dataclass or a NamedTuple")


def _to_json(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return [_to_json(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _to_json(v) for k, v in value.items()}
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        return value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"cannot serialise a {type(value).__name__} field")


def pack_records(objs: list[Any]) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Flatten same-typed dataclass records into concatenated tensors and JSON metadata.

    Args:
        objs: dataclass (or NamedTuple) instances of one type; tensor fields must keep
            their dtype and number of dimensions across records (None is allowed).

    Returns:
        ``(tensors, meta)``: tensors named ``<field>.data`` / ``.shapes`` / ``.present``
        and JSON-able metadata (class name, field kinds, the non-tensor values).
    """
    if not objs:
        return {}, {"cls": None, "n": 0, "fields": {}}
    columns: dict[str, list[Any]] = {name: [] for name in _fields_of(objs[0])}
    for obj in objs:
        for name, value in _fields_of(obj).items():
            columns[name].append(value)
    tensors: dict[str, torch.Tensor] = {}
    fields: dict[str, Any] = {}
    for name, values in columns.items():
        sample = next((v for v in values if v is not None), None)
        if isinstance(sample, (torch.Tensor, np.ndarray)):
            as_numpy = isinstance(sample, np.ndarray)
            ts = [None if v is None else torch.as_tensor(v) for v in values]
            ref = torch.as_tensor(sample)
            for t in ts:
                if t is not None and (t.dtype != ref.dtype or t.dim() != ref.dim()):
                    raise TypeError(f"field {name!r} changes dtype or rank between records")
            present = torch.tensor([t is not None for t in ts], dtype=torch.bool)
            shapes = torch.tensor([list(t.shape) if t is not None else [0] * ref.dim() for t in ts], dtype=torch.int64)
            data = [t.reshape(-1) for t in ts if t is not None]
            tensors[f"{name}.data"] = torch.cat(data) if data else torch.empty(0, dtype=ref.dtype)
            tensors[f"{name}.shapes"] = shapes.reshape(len(ts), ref.dim())
            tensors[f"{name}.present"] = present
            fields[name] = {"kind": "numpy" if as_numpy else "tensor"}
        else:
            fields[name] = {"kind": "tuple" if isinstance(sample, tuple) else "json", "values": _to_json(values)}
    return tensors, {"cls": type(objs[0]).__name__, "n": len(objs), "fields": fields}


def unpack_records(cls: type, tensors: dict[str, torch.Tensor], meta: dict[str, Any]) -> list[Any]:
    """Invert :func:`pack_records`.

    Args:
        cls: the record type to rebuild (called with the fields as keywords).
        tensors: the tensors from :func:`pack_records`.
        meta: the metadata from :func:`pack_records`.

    Returns:
        The records, in order.

    Raises:
        ReplayFormatError: when the metadata names another type or is inconsistent.
    """
    n = int(meta["n"])
    if n == 0:
        return []
    if meta["cls"] != cls.__name__:
        raise ReplayFormatError(f"replay holds {meta['cls']} records, expected {cls.__name__}")
    columns: dict[str, list[Any]] = {}
    for name, spec in meta["fields"].items():
        if spec["kind"] in ("tensor", "numpy"):
            data, shapes, present = tensors[f"{name}.data"], tensors[f"{name}.shapes"], tensors[f"{name}.present"]
            if shapes.shape[0] != n or present.shape[0] != n:
                raise ReplayFormatError(f"field {name!r}: shape table does not match {n} records")
            out: list[Any] = []
            offset = 0
            for shape, here in zip(shapes.tolist(), present.tolist(), strict=True):
                if not here:
                    out.append(None)
                    continue
                size = int(np.prod(shape)) if shape else 1
                t = data[offset : offset + size].reshape(shape).clone()
                offset += size
                out.append(t.numpy() if spec["kind"] == "numpy" else t)
            if offset != data.numel():
                raise ReplayFormatError(f"field {name!r}: data length does not match its shapes")
            columns[name] = out
        else:
            values = spec["values"]
            columns[name] = [tuple(v) if spec["kind"] == "tuple" and v is not None else v for v in values]
    return [cls(**{name: col[i] for name, col in columns.items()}) for i in range(n)]


@dataclass
class ReplaySample:
    """A sampled batch; observations still need ``agent.collate``."""

    obs: list[Any]
    """Encoded observations, length B."""
    actions: torch.Tensor
    """(B, 3) int64 rows (element, kind, field)."""
    rewards: torch.Tensor
    """(B,) float32."""
    next_obs: list[Any]
    """Encoded next observations, length B."""
    dones: torch.Tensor
    """(B,) float32, 1.0 where the episode ended at this step."""


class ReplayBuffer:
    """A circular buffer of transitions with uniform sampling.

    Args:
        capacity: the most transitions kept; the oldest are overwritten.
        seed: seed of the sampling generator.
    """

    def __init__(self, capacity: int, seed: int = 0) -> None:
        """Allocate the buffer."""
        if capacity <= 0:
            raise ValueError("capacity must be positive")
        self.capacity = int(capacity)
        self.obs: list[Any] = [None] * self.capacity
        self.next_obs: list[Any] = [None] * self.capacity
        self.actions = np.zeros((self.capacity, 3), dtype=np.int64)
        self.rewards = np.zeros(self.capacity, dtype=np.float32)
        self.dones = np.zeros(self.capacity, dtype=np.float32)
        self.pos = 0
        self.full = False
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        """Transitions currently stored."""
        return self.capacity if self.full else self.pos

    def add(self, obs: Any, action: Any, reward: float, next_obs: Any, done: bool) -> None:
        """Store one transition.

        Args:
            obs: encoded observation the action was chosen in.
            action: ``(element, kind, field)`` as a sequence or a (3,) tensor.
            reward: reward used for learning (augmented when enabled).
            next_obs: encoded observation after the step (ignored by the target when done).
            done: whether the episode ended at this step.
        """
        self.obs[self.pos] = obs
        self.next_obs[self.pos] = next_obs
        self.actions[self.pos] = np.asarray(action, dtype=np.int64).reshape(3)
        self.rewards[self.pos] = reward
        self.dones[self.pos] = float(done)
        self.pos = (self.pos + 1) % self.capacity
        self.full = self.full or self.pos == 0

    def sample(self, batch_size: int) -> ReplaySample:
        """Draw ``batch_size`` transitions uniformly with replacement."""
        if len(self) == 0:
            raise ValueError("cannot sample from an empty buffer")
        idx = self.rng.integers(0, len(self), size=batch_size)
        return ReplaySample(
            obs=[self.obs[i] for i in idx],
            actions=torch.from_numpy(self.actions[idx]),
            rewards=torch.from_numpy(self.rewards[idx]),
            next_obs=[self.next_obs[i] for i in idx],
            dones=torch.from_numpy(self.dones[idx]),
        )

    # ------------------------------------------------------------ persistence --
    def state_dict(self, tag: int | None = None) -> dict[str, Any]:
        """The buffer as tensors plus one JSON string (safe for ``weights_only`` loading).

        ``tag`` is stored with it (the run folder's global step), so a checkpoint can tell its own
        replay file from one written just before or after it.
        """
        n = len(self)
        unique: list[Any] = []
        index: dict[int, int] = {}

        def ref(obj: Any) -> int:
            key = id(obj)
            if key not in index:
                index[key] = len(unique)
                unique.append(obj)
            return index[key]

        obs_idx = torch.tensor([ref(self.obs[i]) for i in range(n)], dtype=torch.int64)
        next_idx = torch.tensor([ref(self.next_obs[i]) for i in range(n)], dtype=torch.int64)
        obs_tensors, obs_meta = pack_records(unique)
        meta = {
            "capacity": self.capacity,
            "pos": self.pos,
            "full": self.full,
            "rng": self.rng.bit_generator.state,
            "obs": obs_meta,
            "tag": tag,
        }
        return {
            "format": REPLAY_FORMAT,
            "version": REPLAY_VERSION,
            "meta": json.dumps(meta),
            "tensors": {
                "obs_index": obs_idx,
                "next_index": next_idx,
                "actions": torch.from_numpy(self.actions[:n].copy()),
                "rewards": torch.from_numpy(self.rewards[:n].copy()),
                "dones": torch.from_numpy(self.dones[:n].copy()),
                **{f"obs/{k}": v for k, v in obs_tensors.items()},
            },
        }

    def load_state_dict(self, state: dict[str, Any], obs_cls: type) -> int | None:
        """Restore from :meth:`state_dict` output.

        Args:
            state: the saved state.
            obs_cls: the observation record type (``agent.EncodedObs``).

        Raises:
            ReplayFormatError: on a wrong format, version, capacity or observation type.
        """
        if not isinstance(state, dict) or state.get("format") != REPLAY_FORMAT:
            raise ReplayFormatError("not a qweb replay file")
        if state.get("version") != REPLAY_VERSION:
            raise ReplayFormatError(f"replay format version {state.get('version')}, expected {REPLAY_VERSION}")
        try:
            meta = json.loads(state["meta"])
            tensors = state["tensors"]
            if int(meta["capacity"]) != self.capacity:
                raise ReplayFormatError(f"replay capacity {meta['capacity']} differs from buffer_size {self.capacity}")
            obs_tensors = {k[4:]: v for k, v in tensors.items() if k.startswith("obs/")}
            unique = unpack_records(obs_cls, obs_tensors, meta["obs"])
            n = int(tensors["actions"].shape[0])
            self.obs = [unique[i] for i in tensors["obs_index"].tolist()] + [None] * (self.capacity - n)
            self.next_obs = [unique[i] for i in tensors["next_index"].tolist()] + [None] * (self.capacity - n)
            self.actions[:n] = tensors["actions"].numpy()
            self.rewards[:n] = tensors["rewards"].numpy()
            self.dones[:n] = tensors["dones"].numpy()
        except (KeyError, IndexError, TypeError, RuntimeError) as exc:
            raise ReplayFormatError(f"replay file is inconsistent: {exc}") from exc
        self.pos, self.full = int(meta["pos"]), bool(meta["full"])
        self.rng.bit_generator.state = meta["rng"]
        return meta.get("tag")

    def save(self, path: str | os.PathLike, tag: int | None = None) -> None:
        """Write the buffer (and ``tag``) with its digest, atomically (temp file, then ``os.replace``)."""
        save_verified(self.state_dict(tag), Path(path))

    def load(self, path: str | os.PathLike, obs_cls: type) -> int | None:
        """Restore from a file written by :meth:`save`; returns the tag it was saved with (None: none).

        Raises:
            ReplayFormatError: when the file cannot be read safely, is corrupt (CRC or digest)
                or does not match.
        """
        try:
            check_archive(path)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # torch warns about plain pickles before refusing them
                state = torch.load(path, map_location="cpu", weights_only=True)
            if isinstance(state, dict):
                check_digest(state)
        except IntegrityError as exc:
            raise ReplayFormatError(f"corrupt replay file {path}: {exc}") from exc
        except Exception as exc:  # noqa: BLE001 - torch raises many types for bad files
            raise ReplayFormatError(f"cannot read replay file {path}: {str(exc).splitlines()[0]}") from exc
        return self.load_state_dict(state, obs_cls)
