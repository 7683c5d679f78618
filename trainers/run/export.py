"""A policy file to ship: a checkpoint cut down to what greedy evaluation reads.

Training checkpoints carry the target network, Adam's moments, the random streams and a
20,000-row embedding table of which a run uses a few hundred rows. ``export_policy`` keeps the
online network only, cuts the embedding table to the vocabulary's words (ids are given in order,
so the rows past the last word were never read), drops the words still waiting for their
``min_count`` (evaluation never grows the vocabulary: they read ``<unk>`` either way) and may
store the weights in half precision. Loading casts them back to float32. Greedy actions are
those of the full checkpoint, exactly without ``half``; with ``half`` a benchmark says whether
the result holds (``qweb export`` prints both file sizes; shipped files state their test result).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from trainers.run.checkpoint import Checkpoint, CheckpointError, load_checkpoint, save_checkpoint
from trainers.run.integrity import file_sha256

EMBEDDING_KEY = "embedding.weight"
"""The word-embedding table's entry in QWeb's state dict."""


def export_policy(src: str | os.PathLike, dst: str | os.PathLike, half: bool = True) -> dict[str, Any]:
    """Write the evaluation-only form of checkpoint ``src`` to ``dst``; what was kept, as a dict.

    Raises:
        CheckpointError: ``src`` is no qweb checkpoint, or its weights hold no embedding table.
    """
    ckpt = load_checkpoint(src)
    if EMBEDDING_KEY not in ckpt.model:
        raise CheckpointError(f"{src}: no {EMBEDDING_KEY} among the weights; not a QWeb checkpoint")
    words = list(ckpt.vocab["words"])
    model = dict(ckpt.model)
    model[EMBEDDING_KEY] = model[EMBEDDING_KEY][: len(words)].clone()
    if half:
        model = {k: v.half() if v.is_floating_point() else v for k, v in model.items()}
    configs = {name: dict(c) for name, c in ckpt.configs.items()}
    configs["model"]["vocab_size"] = max(len(words), 2)
    vocab = {**ckpt.vocab, "words": words, "pending": {}, "frozen": True, "max_size": max(len(words), 2)}
    run = dict(ckpt.extra.get("run") or {})
    out = Checkpoint(task=ckpt.task, model=model, target={}, optimizer={}, vocab=vocab, configs=configs,
                     counters=dict(ckpt.counters),
                     extra={"exported": {"from_sha256": file_sha256(src), "half": bool(half), "words": len(words)},
                            "run": run, **({"best_score": ckpt.extra["best_score"]} if "best_score" in ckpt.extra else {})})
    save_checkpoint(dst, out)
    return {"task": ckpt.task, "words": len(words), "half": bool(half), "bytes": Path(dst).stat().st_size,
            "source_bytes": Path(src).stat().st_size, "preset": run.get("preset"), "seed": configs.get("dqn", {}).get("seed")}

