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
    if type(value) is list and all(type(v) is int for v in value):
        return value  # refs, the common case: already JSON
    if isinstance(value, (list, tuple)):
        return [_to_json(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _to_json(v) for k, v in value.items()}
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        return value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"cannot serialise a {type(value).__name__} field")


def pack_records(objs: list[Any], cache: dict[int, tuple[Any, list[Any]]] | None = None,
                 ) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Flatten same-typed dataclass records into concatenated tensors and JSON metadata.

    Args:
        objs: dataclass (or NamedTuple) instances of one type; tensor fields must keep
            their dtype and number of dimensions across records (None is allowed).
        cache: each record's flattened fields by ``id``, kept between calls (a replay packs the
            same records at every checkpoint); replaced by the entries of ``objs``.

    Returns:
        ``(tensors, meta)``: tensors named ``<field>.data`` / ``.shapes`` / ``.present``
        and JSON-able metadata (class name, field kinds, the non-tensor values).
    """
    if not objs:
        return {}, {"cls": None, "n": 0, "fields": {}}
    names = list(_fields_of(objs[0]))
    cls = type(objs[0])
    if any(type(obj) is not cls for obj in objs):
        raise TypeError(f"records of more than one type (the first is {cls.__name__})")
    # Every checkpoint packs the whole replay (12k records of 13 fields on a short run): the
    # work per record, a numpy view of each tensor field, is done once per record and cached.
    rows = []
    kept: dict[int, tuple[Any, list[Any]]] = {}
    for obj in objs:
        hit = cache.get(id(obj)) if cache is not None else None
        parts = hit[1] if hit is not None and hit[0] is obj else _record_parts(obj, names)
        kept[id(obj)] = (obj, parts)
        rows.append(parts)
    if cache is not None:
        cache.clear()
        cache.update(kept)
    tensors: dict[str, torch.Tensor] = {}
    fields: dict[str, Any] = {}
    for j, name in enumerate(names):
        column = [row[j] for row in rows]
        sample = next((getattr(obj, name) for obj in objs if getattr(obj, name) is not None), None)
        if isinstance(sample, (torch.Tensor, np.ndarray)):
            tensors.update(_pack_column(name, column, torch.as_tensor(sample)))
            fields[name] = {"kind": "numpy" if isinstance(sample, np.ndarray) else "tensor"}
        else:
            fields[name] = {"kind": "tuple" if isinstance(sample, tuple) else "json", "values": _to_json(column)}
    return tensors, {"cls": cls.__name__, "n": len(objs), "fields": fields}


def _record_parts(obj: Any, names: list[str]) -> list[Any]:
    """A record's fields, each tensor or array as ``(flat numpy view, shape)``."""
    parts: list[Any] = []
    for name in names:
        v = getattr(obj, name)
        if isinstance(v, (torch.Tensor, np.ndarray)):
            a = v.numpy() if isinstance(v, torch.Tensor) else v
            parts.append((a.reshape(-1), a.shape))
        else:
            parts.append(v)
    return parts


def _pack_column(name: str, column: list[Any], ref: torch.Tensor) -> dict[str, torch.Tensor]:
    """One tensor field of every record: its data concatenated, a shape table and a presence mask."""
    dtype, ndim = ref.numpy().dtype, ref.dim()
    for part in column:
        flat = type(part) is tuple and len(part) == 2 and isinstance(part[0], np.ndarray)
        if part is not None and (not flat or part[0].dtype != dtype or len(part[1]) != ndim):
            raise TypeError(f"field {name!r} changes dtype or rank between records")
    present = [part is not None for part in column]
    shapes = np.array([part[1] if part is not None else (0,) * ndim for part in column], dtype=np.int64)
    data = [part[0] for part in column if part is not None]
    return {
        f"{name}.data": torch.from_numpy(np.concatenate(data)) if data else torch.empty(0, dtype=ref.dtype),
        f"{name}.shapes": torch.from_numpy(shapes.reshape(len(column), ndim)),
        f"{name}.present": torch.tensor(present, dtype=torch.bool),
    }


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
        self._pack_cache: dict[int, tuple[Any, list[Any]]] = {}  # pack_records' cache, between saves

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
        obs_tensors, obs_meta = pack_records(unique, self._pack_cache)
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
