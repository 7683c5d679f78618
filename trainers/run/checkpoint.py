"""Checkpoints: written with ``torch.save``, read with ``torch.load(weights_only=True)`` only.

A checkpoint is a dict of tensors and plain values (str, int, float, bool, lists, dicts),
so the restricted unpickler of ``weights_only`` can read it and nothing else is ever
unpickled. The vocabulary is stored as a JSON string (``Vocabulary.to_dict``), the
configs as ``dataclasses.asdict`` dicts (as nanoGPT saves ``model_args``).

Anything wrong is refused with a one-line :class:`CheckpointError`: a missing, corrupt or
truncated file, a file holding other objects than tensors and plain data, another format
or version, or configs / vocabulary that do not match what the caller expects. Every file
is checked before it is used (``trainers.run.integrity``): the zip's CRCs before unpickling, then
the SHA-256 digest written with it over the tensors and plain values (files written before
digests existed are checked by their CRCs alone). A model config is validated by its own
dataclass before any network is built, so a crafted size is refused without allocating.
"""

from __future__ import annotations

import json
import logging
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from trainers.run.integrity import IntegrityError, check_archive, check_digest, save_verified

logger = logging.getLogger(__name__)

CHECKPOINT_FORMAT = "qweb-checkpoint"
CHECKPOINT_VERSION = 1
_REQUIRED = ("task", "model", "target", "optimizer", "vocab", "configs", "counters")


class CheckpointError(ValueError):
    """A checkpoint that cannot be used: unreadable, of another format, or mismatched."""


@dataclass
class Checkpoint:
    """Everything needed to evaluate a policy or resume its training."""

    task: str
    """Task name the policy was trained on."""
    model: dict[str, torch.Tensor]
    """Online network ``state_dict``."""
    target: dict[str, torch.Tensor]
    """Target network ``state_dict``."""
    optimizer: dict[str, Any]
    """Optimizer ``state_dict``."""
    vocab: dict[str, Any]
    """``Vocabulary.to_dict()``."""
    configs: dict[str, dict[str, Any]]
    """``dataclasses.asdict`` of each config, by name (model, dqn, reward, curriculum)."""
    counters: dict[str, int]
    """Progress counters (global_step, episodes, updates)."""
    rng: dict[str, Any] = field(default_factory=dict)
    """RNG states: tensors or JSON strings."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Other plain values (elapsed time, ...)."""

    @property
    def finished(self) -> bool:
        """Whether the run is over: at the steps it was started for, or ended by its stop rule (``dqn.stop_success``)."""
        if (self.extra.get("stop_rule") or {}).get("stopped_at") is not None:
            return True
        return self.counters["global_step"] >= int((self.extra.get("run") or {}).get("steps", 0))


def save_checkpoint(path: str | os.PathLike, ckpt: Checkpoint) -> None:
    """Write a checkpoint with its digest, atomically: to a temp file in the same folder, then ``os.replace``.

    Args:
        path: destination file.
        ckpt: what to save.
    """
    path = Path(path)
    payload = {
        "format": CHECKPOINT_FORMAT,
        "version": CHECKPOINT_VERSION,
        "task": ckpt.task,
        "model": ckpt.model,
        "target": ckpt.target,
        "optimizer": ckpt.optimizer,
        "vocab": json.dumps(ckpt.vocab),
        "configs": ckpt.configs,
        "counters": {k: int(v) for k, v in ckpt.counters.items()},
        "rng": ckpt.rng,
        "extra": ckpt.extra,
    }
    save_verified(payload, path)
    logger.debug("wrote checkpoint %s", path)


def load_checkpoint(path: str | os.PathLike) -> Checkpoint:
    """Read a checkpoint with the restricted unpickler, after checking its CRCs; then check its digest.

    Args:
        path: a file written by :func:`save_checkpoint`.

    Returns:
        The checkpoint (tensors on the CPU).

    Raises:
        CheckpointError: when the file is missing, unreadable, corrupt (CRC or digest),
            holds arbitrary objects, or is not a qweb checkpoint of this version.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}")
    try:
        check_archive(path)
    except IntegrityError as exc:
        raise CheckpointError(f"{path}: corrupt checkpoint: {exc}") from exc
    try:
        with warnings.catch_warnings():
            # A plain pickle makes torch warn about its protocol before refusing it.
            warnings.simplefilter("ignore")
            payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - zip, EOF, unpickling errors all mean "refuse"
        msg = str(exc)
        if "Unsupported global" in msg:
            raise CheckpointError(
                f"{path}: holds objects other than tensors and plain data; refusing to unpickle it"
            ) from exc
        if "Weights only load failed" in msg:
            raise CheckpointError(f"{path}: corrupt or not a torch checkpoint; refusing to unpickle it") from exc
        first = msg.strip().splitlines()[0] if msg.strip() else type(exc).__name__
        raise CheckpointError(f"{path}: corrupt or truncated checkpoint ({first})") from exc
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: not a qweb checkpoint")
    if payload.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(
            f"{path}: checkpoint format version {payload.get('version')}, this code reads {CHECKPOINT_VERSION}"
        )
    try:
        if not check_digest(payload):
            logger.debug("%s has no digest (written before digests); its CRCs checked out", path)
    except IntegrityError as exc:
        raise CheckpointError(f"{path}: corrupt checkpoint: {exc}") from exc
    missing = [k for k in _REQUIRED if k not in payload]
    if missing:
        raise CheckpointError(f"{path}: checkpoint lacks {', '.join(missing)}")
    try:
        vocab = json.loads(payload["vocab"])
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"{path}: vocabulary is not valid JSON") from exc
    return Checkpoint(
        task=str(payload["task"]),
        model=payload["model"],
        target=payload["target"],
        optimizer=payload["optimizer"],
        vocab=vocab,
        configs=payload["configs"],
        counters=dict(payload["counters"]),
        rng=payload.get("rng", {}),
        extra=payload.get("extra", {}),
    )


def grown_state(fresh: dict[str, torch.Tensor], saved: dict[str, torch.Tensor], source: str) -> dict[str, torch.Tensor]:
    """``saved`` weights in the shapes of ``fresh``, for a network that only adds inputs or parts.

    A parameter with one shape in both is copied. One whose last dimension grew (inputs appended
    at the end of a layer's input) gets the saved columns first and zeros after, so the new
    network computes what the saved one did until training moves the new weights. A parameter
    only ``fresh`` has keeps its initial value. Anything else is refused.

    Raises:
        CheckpointError: a saved parameter this network lacks, or one of another shape.
    """
    lacking = sorted(set(saved) - set(fresh))
    if lacking:
        raise CheckpointError(f"--init-from {source}: this network has no {', '.join(lacking)} "
                              "(a part the checkpoint's config turned on is off here)")
    out = {}
    for name, new in fresh.items():
        old = saved.get(name)
        if old is None or old.shape == new.shape:
            out[name] = new.detach().clone() if old is None else old.detach().clone()
        elif old.dim() == new.dim() and old.shape[:-1] == new.shape[:-1] and old.shape[-1] < new.shape[-1]:
            out[name] = torch.zeros_like(new)
            out[name][..., : old.shape[-1]] = old
        else:
            raise CheckpointError(f"--init-from {source}: {name} is {tuple(old.shape)} there and "
                                  f"{tuple(new.shape)} here; only added inputs and parts carry over")
    return out


def init_weights(model: torch.nn.Module, path: str | os.PathLike) -> dict[str, Any]:
    """Load checkpoint ``path``'s weights into ``model`` through ``grown_state``; returns its vocabulary dict."""
    saved = load_checkpoint(path)
    model.load_state_dict(grown_state(model.state_dict(), saved.model, str(path)))
    return saved.vocab


def _normalise(value: Any) -> Any:
    # Tuples come back from torch/JSON as lists or tuples; compare them alike.
    if isinstance(value, (list, tuple)):
        return [_normalise(v) for v in value]
    if isinstance(value, dict):
        return {k: _normalise(v) for k, v in value.items()}
    return value


def check_compatible(
    ckpt: Checkpoint,
    *,
    task: str | None = None,
    configs: dict[str, dict[str, Any]] | None = None,
    vocab: dict[str, Any] | None = None,
    defaults: dict[str, dict[str, Any]] | None = None,
    ignore: dict[str, frozenset[str]] | None = None,
) -> None:
    """Refuse a checkpoint whose task, configs or vocabulary differ from what is expected.

    Args:
        ckpt: the loaded checkpoint.
        task: expected task name.
        configs: expected configs by name; every field must match.
        vocab: expected ``Vocabulary.to_dict()``.
        defaults: per config, the default of every field; a field the checkpoint lacks (it was
            written before the field existed) counts as its default.
        ignore: per config, fields allowed to differ.

    Raises:
        CheckpointError: naming the first differences.
    """
    if task is not None and ckpt.task != task:
        raise CheckpointError(f"checkpoint was trained on task {ckpt.task!r}, not {task!r}")
    for name, expected in (configs or {}).items():
        saved = ckpt.configs.get(name)
        if saved is None:
            raise CheckpointError(f"checkpoint has no {name} config")
        known = (defaults or {}).get(name, {})
        # A field added after the checkpoint was written compares as its default value.
        saved = {**{k: v for k, v in known.items() if k not in saved}, **saved}
        diffs = [
            f"{k}: checkpoint {saved.get(k, '<missing>')!r} vs {expected.get(k, '<missing>')!r}"
            for k in sorted(set(saved) | set(expected))
            if k not in (ignore or {}).get(name, ()) and _normalise(saved.get(k)) != _normalise(expected.get(k))
        ]
        if diffs:
            more = f" (+{len(diffs) - 3} more)" if len(diffs) > 3 else ""
            raise CheckpointError(f"{name} config mismatch: {'; '.join(diffs[:3])}{more}")
    if vocab is not None and _normalise(vocab) != _normalise(ckpt.vocab):
        raise CheckpointError("vocabulary mismatch between checkpoint and caller")


@dataclass
class LoadedPolicy:
    """A network and vocabulary rebuilt from a checkpoint, in eval mode."""

    model: Any
    """``agent.QWeb`` with the online weights."""
    vocab: Any
    """``agent.Vocabulary``, frozen."""
    config: Any
    """``agent.QWebConfig``."""
    task: str
    """Task the policy was trained on."""
    counters: dict[str, int]
    """Progress counters at save time."""
    greedy: str = "composite"
    """How the policy was evaluated in training (``DQNConfig.greedy``)."""
    avoid_noops: bool = False
    """Whether it acted without repeating no-ops (``DQNConfig.avoid_noops``)."""
    avoid_loops: bool = False
    """Whether it acted without repeating any action in a state (``DQNConfig.avoid_loops``)."""
    element_cap: int = 100
    """Most DOM elements its run observed (``run.element_cap``): what it is evaluated on by default."""
    label_names: str | None = None
    """How its run read form controls' names (``run.label_names``; None: the task's)."""


def load_policy(path: str | os.PathLike) -> LoadedPolicy:
    """Rebuild a QWeb and its vocabulary from a checkpoint, ready for greedy evaluation.

    Args:
        path: checkpoint file.

    Returns:
        The policy parts; the network is in eval mode and the vocabulary frozen.

    Raises:
        CheckpointError: on any problem with the file or a config / vocabulary that does
            not fit the saved weights.
    """
    # Imported here so that saving and reading checkpoints works without the network.
    from agent import QWeb, QWebConfig, Vocabulary
    from trainers.run.config import config_from_dict

    ckpt = load_checkpoint(path)
    try:
        config = config_from_dict(QWebConfig, ckpt.configs["model"])
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{path}: model config does not fit this code: {exc}") from exc
    try:
        vocab = Vocabulary.from_dict(ckpt.vocab)
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{path}: vocabulary does not fit this code: {exc}") from exc
    vocab_size = getattr(config, "vocab_size", None)
    if vocab_size is not None and len(vocab) > vocab_size:
        raise CheckpointError(f"{path}: vocabulary of {len(vocab)} words exceeds vocab_size {vocab_size}")
    vocab.freeze()
    model = QWeb(config)
    weights = {k: v.float() if v.dtype == torch.float16 else v for k, v in ckpt.model.items()}  # exported in half
    try:
        model.load_state_dict(weights)
    except RuntimeError as exc:
        first = str(exc).strip().splitlines()
        detail = first[1].strip() if len(first) > 1 else first[0]
        raise CheckpointError(f"{path}: weights do not match the model config ({detail})") from exc
    model.eval()
    dqn = ckpt.configs.get("dqn", {})
    greedy = str(dqn.get("greedy", "composite"))
    return LoadedPolicy(model=model, vocab=vocab, config=config, task=ckpt.task, counters=ckpt.counters, greedy=greedy,
                        avoid_noops=bool(dqn.get("avoid_noops", False)), avoid_loops=bool(dqn.get("avoid_loops", False)),
                        element_cap=int((ckpt.extra.get("run") or {}).get("element_cap") or 100),
                        label_names=(ckpt.extra.get("run") or {}).get("label_names"))
