"""The files of a training run: checkpoint.pt, replay.pt, best.pt and the learning curve.

A trainer *has* a :class:`RunFolder` (composition, as Stable-Baselines3's DQN has a replay
buffer): the folder knows the file names, the order a save writes them in so that a kill
anywhere leaves a run that resumes, and the checks that a checkpoint and a replay belong
together; the trainer knows what its checkpoint holds. Both trainers use it, the DQN one
(``trainers.dqn.trainer``) and INET's (``trainers.meta.inet_trainer``).
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

from agent import EncodedObs
from trainers.dqn.replay import ReplayBuffer, ReplayFormatError
from trainers.run.checkpoint import Checkpoint, CheckpointError, load_checkpoint, save_checkpoint
from trainers.run.plot import plot_learning_curve

logger = logging.getLogger(__name__)

CHECKPOINT_NAME = "checkpoint.pt"
REPLAY_NAME = "replay.pt"
REPLAY_NEXT_NAME = "replay.next.pt"
"""The replay of a save in progress: written before checkpoint.pt, renamed to replay.pt after it."""
BEST_NAME = "best.pt"
"""The policy of the best periodic evaluation so far (:meth:`RunFolder.save_best`)."""
METRICS_NAME = "metrics.jsonl"


class RunFolder:
    """One run's folder and the files in it.

    Args:
        out: the folder (made when missing).
    """

    def __init__(self, out: str | os.PathLike) -> None:
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)

    @property
    def checkpoint_path(self) -> Path:
        """``checkpoint.pt``: the run's state at its last save."""
        return self.out / CHECKPOINT_NAME

    @property
    def metrics_path(self) -> Path:
        """``metrics.jsonl``: one line of metrics per log interval and evaluation."""
        return self.out / METRICS_NAME

    def save(self, ckpt: Checkpoint, rb: ReplayBuffer) -> None:
        """Write the replay, then checkpoint.pt (each atomically).

        A kill may land anywhere in between: the new replay goes to replay.next.pt first and
        becomes replay.pt only once checkpoint.pt is written, and each carries the step it was
        saved at, so a resume always finds the replay of its own checkpoint (:meth:`load_replay`).
        """
        rb.save(self.out / REPLAY_NEXT_NAME, tag=int(ckpt.counters["global_step"]))
        save_checkpoint(self.checkpoint_path, ckpt)
        os.replace(self.out / REPLAY_NEXT_NAME, self.out / REPLAY_NAME)

    def load(self) -> Checkpoint:
        """The run's checkpoint.pt."""
        return load_checkpoint(self.checkpoint_path)

    def load_replay(self, rb: ReplayBuffer, ckpt: Checkpoint) -> None:
        """Load into ``rb`` the replay saved with ``ckpt``: replay.next.pt when the kill fell after checkpoint.pt.

        Raises:
            CheckpointError: when no replay of this checkpoint's step is there.
        """
        step = int(ckpt.counters["global_step"])
        nxt = self.out / REPLAY_NEXT_NAME
        if nxt.exists():
            try:
                if rb.load(nxt, obs_cls=EncodedObs) == step:
                    os.replace(nxt, self.out / REPLAY_NAME)
                    return self._check_replay(rb, ckpt)
            except ReplayFormatError:
                logger.info("%s: an interrupted save left %s; using %s", self.out, nxt.name, REPLAY_NAME)
            nxt.unlink()  # the save that wrote it never reached checkpoint.pt
        try:
            tag = rb.load(self.out / REPLAY_NAME, obs_cls=EncodedObs)
        except ReplayFormatError as exc:
            raise CheckpointError(f"cannot resume from {self.out}: {exc}") from exc
        if tag is not None and tag != step:
            raise CheckpointError(f"{self.out}: replay.pt was saved at step {tag}, checkpoint.pt at {step}")
        return self._check_replay(rb, ckpt)

    def _check_replay(self, rb: ReplayBuffer, ckpt: Checkpoint) -> None:
        if (rb.pos, len(rb)) != (ckpt.extra.get("replay_pos"), ckpt.extra.get("replay_len")):
            raise CheckpointError(f"{self.out}: replay.pt does not belong to checkpoint.pt (interrupted save?)")

    def save_best(self, ckpt: Checkpoint) -> None:
        """Write best.pt (a full checkpoint whose ``extra["best_score"]`` ranks it)."""
        save_checkpoint(self.out / BEST_NAME, ckpt)

    def best_score(self) -> tuple[float, ...] | None:
        """The score best.pt was kept for, or None when the run has none yet.

        best.pt may be newer than checkpoint.pt (an evaluation after the last save), so a resume
        reads its own score instead of the checkpoint's.
        """
        if not (self.out / BEST_NAME).exists():
            return None
        return tuple(load_checkpoint(self.out / BEST_NAME).extra.get("best_score", ())) or None

    def plot(self, title: str) -> None:
        """Redraw learning_curve.png from metrics.jsonl."""
        plot_learning_curve(self.metrics_path, self.out / "learning_curve.png", title)
