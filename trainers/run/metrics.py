"""Metric lines (``metrics.jsonl``), episode statistics and wall-clock accounting."""

from __future__ import annotations

import json
import logging
import math
import os
import time
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

logger = logging.getLogger(__name__)

TENSORBOARD_DIR = "tb"
"""Folder of a run that holds its TensorBoard event files (``tensorboard --logdir RUN/tb``)."""


class MetricsWriter:
    """Appends one JSON object per line; keys are namespaced (``rollout/success_rate``).

    When the ``tensorboard`` package is installed (the ``tensorboard`` extra), every numeric
    value also goes to TensorBoard event files in ``tb/`` beside ``metrics.jsonl``, under the
    same tag, so ``tensorboard --logdir runs/`` shows the curves of every run.

    Args:
        path: the ``metrics.jsonl`` file.
        resume_step: when resuming, lines logged after this step (written after the
            checkpoint the run resumes from) are dropped first; None starts a new file.
            TensorBoard drops its events after that step the same way (``purge_step``).
        tensorboard: write event files when the package is there (False: never).
    """

    def __init__(self, path: str | os.PathLike, resume_step: int | None = None, tensorboard: bool = True) -> None:
        """Open (and trim, on resume) the file."""
        self.path = Path(path)
        if resume_step is None or not self.path.exists():
            self.path.write_text("")
        else:
            kept = [line for line in read_metrics(self.path) if line.get("global_step", 0) <= resume_step]
            tmp = self.path.with_name(self.path.name + ".tmp")
            tmp.write_text("".join(json.dumps(line) + "\n" for line in kept))
            os.replace(tmp, self.path)
        self._tb = _tensorboard_writer(self.path.parent / TENSORBOARD_DIR, resume_step) if tensorboard else None

    def write(self, global_step: int, values: dict[str, Any]) -> None:
        """Append one line with ``global_step`` and the given values (NaN becomes null)."""
        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in values.items()}
        with self.path.open("a") as fh:
            fh.write(json.dumps({"global_step": int(global_step), **clean}) + "\n")
        if self._tb is not None:
            for key, value in clean.items():
                if isinstance(value, (int, float)) and not isinstance(value, bool):
                    self._tb.add_scalar(key, value, int(global_step))
            self._tb.flush()

    def close(self) -> None:
        """Close the TensorBoard writer (the JSON lines need no closing). Safe twice."""
        if self._tb is not None:
            self._tb.close()
            self._tb = None


def _tensorboard_writer(folder: Path, resume_step: int | None) -> Any:
    """A ``SummaryWriter`` on ``folder``, or None when TensorBoard is not installed."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:  # the optional extra is absent: metrics.jsonl and the PNG remain
        logger.debug("tensorboard not installed; no event files")
        return None
    # purge_step: a resumed run hides the events an interrupted run logged after its checkpoint.
    return SummaryWriter(str(folder), purge_step=None if resume_step is None else resume_step + 1)


def read_metrics(path: str | os.PathLike) -> list[dict[str, Any]]:
    """All lines of a ``metrics.jsonl`` file (a torn last line is skipped)."""
    out = []
    for line in Path(path).read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


class EpisodeWindow:
    """Success, return and length of the most recent episodes."""

    def __init__(self, size: int = 100) -> None:
        """Keep the last ``size`` episodes."""
        self.success: deque[float] = deque(maxlen=size)
        self.reward: deque[float] = deque(maxlen=size)
        self.length: deque[float] = deque(maxlen=size)

    def add(self, success: bool, reward: float, length: int) -> None:
        """Record a finished episode."""
        self.success.append(float(success))
        self.reward.append(float(reward))
        self.length.append(float(length))

    def state(self) -> dict[str, list[float]]:
        """The window as plain lists (saved in a checkpoint)."""
        return {"success": list(self.success), "reward": list(self.reward), "length": list(self.length)}

    def load(self, state: dict[str, list[float]]) -> None:
        """Refill the window from :meth:`state`."""
        for name in ("success", "reward", "length"):
            getattr(self, name).clear()
            getattr(self, name).extend(float(x) for x in state.get(name, ()))

    def summary(self) -> dict[str, float]:
        """Means over the window, NaN when empty."""
        def mean(xs: deque[float]) -> float:
            return sum(xs) / len(xs) if xs else float("nan")

        return {
            "rollout/success_rate": mean(self.success),
            "rollout/ep_reward": mean(self.reward),
            "rollout/ep_len": mean(self.length),
        }


class Timers:
    """Cumulative seconds per activity (``time/<name>_seconds``)."""

    def __init__(self, initial: dict[str, float] | None = None) -> None:
        """Start at zero or at saved totals."""
        self.seconds: dict[str, float] = dict(initial or {})

    @contextmanager
    def time(self, name: str) -> Iterator[None]:
        """Add the duration of the ``with`` block to ``name``."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - t0

    def as_metrics(self) -> dict[str, float]:
        """The totals under namespaced keys."""
        return {f"time/{k}_seconds": round(v, 3) for k, v in self.seconds.items()}
