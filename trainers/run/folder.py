"""The files of a training run: checkpoint.pt, replay.pt, best.pt and the learning curve.

:class:`RunFolder` is the half of ``trainers.dqn.trainer.Trainer`` that writes the run's state and
reads it back on ``--resume``; the loop itself stays in ``trainers.dqn.trainer``. It works on the
attributes ``Trainer.__init__`` sets (model, target, optimizer, vocab, rb, counters, timers).
"""

from __future__ import annotations

import dataclasses
import logging
import os
import time
from typing import Any

from agent import EncodedObs, Vocabulary
from trainers.dqn.replay import ReplayFormatError
from trainers.dqn.schedules import legacy_dqn_config
from trainers.run.checkpoint import Checkpoint, CheckpointError, check_compatible, load_checkpoint, save_checkpoint
from trainers.run.metrics import Timers
from trainers.run.plot import plot_learning_curve
from trainers.run.seeding import capture_rng, restore_rng

logger = logging.getLogger(__name__)

CHECKPOINT_NAME = "checkpoint.pt"
REPLAY_NAME = "replay.pt"
REPLAY_NEXT_NAME = "replay.next.pt"
"""The replay of a save in progress: written before checkpoint.pt, renamed to replay.pt after it."""
BEST_NAME = "best.pt"
"""The policy of the best periodic evaluation so far (``RunFolder.keep_best``)."""


class RunFolder:
    """Saving and restoring a ``trainers.dqn.trainer.Trainer`` in its run folder ``self.out``."""

    def _config_objects(self) -> dict[str, Any]:
        """The run's frozen config dataclasses, by the name a checkpoint stores each under."""
        return {"model": self.model_config, "dqn": self.dqn, "reward": self.reward, "curriculum": self.curriculum}

    def configs(self) -> dict[str, dict[str, Any]]:
        """All configs as dicts, by name (saved in every checkpoint)."""
        return {name: dataclasses.asdict(c) for name, c in self._config_objects().items()}

    def save(self) -> None:
        """Write the replay, then checkpoint.pt (each atomically), then the learning curve.

        A kill may land anywhere in between: the new replay goes to replay.next.pt first and
        becomes replay.pt only once checkpoint.pt is written, and each carries the step it was
        saved at, so a resume always finds the replay of its own checkpoint (``_restore``).
        """
        self.rb.save(self.out / REPLAY_NEXT_NAME, tag=self.global_step)
        save_checkpoint(self.out / CHECKPOINT_NAME, self._checkpoint())
        os.replace(self.out / REPLAY_NEXT_NAME, self.out / REPLAY_NAME)
        self.plot()

    def _checkpoint(self, **extra: Any) -> Checkpoint:
        """The run's state now, as a checkpoint (``extra`` added to its plain values)."""
        return Checkpoint(
            task=self.task,
            model=self.model.state_dict(),
            target=self.target.state_dict(),
            optimizer=self.optimizer.state_dict(),
            vocab=self.vocab.to_dict(),
            configs=self.configs(),
            counters={"global_step": self.global_step, "episodes": self.episodes, "updates": self.updates},
            rng=capture_rng(self.gen, self.np_rng),
            extra={
                "replay_pos": self.rb.pos,
                "replay_len": len(self.rb),
                "elapsed_seconds": self.elapsed(),
                "timers": dict(self.timers.seconds),
                "total_steps": self.total_steps,
                "run": {**self.run_info, "steps": self.total_steps} if self.run_info else {},
                "window": self.window.state(),
                # One env: the episode the run stopped inside, replayed on resume (Trainer.resume_running).
                "running": [e.replay_state() if e is not None else None for e in self._episodes]
                if self.dqn.num_envs == 1 else [],
                **({"init_from": self.init_from} if self.init_from else {}),
                **extra,
            },
        )

    def selection_score(self) -> tuple[float, float]:
        """What ranks the last evaluation for ``best.pt``: (success rate, mean reward)."""
        return float(self.last_eval["success_rate"]), float(self.last_eval["mean_reward"])

    def keep_best(self) -> bool:
        """Write best.pt when the last evaluation scores at least as well as every one before.

        The periodic evaluation runs on its own held-out block (``trainers.run.seeding``), never
        the one a benchmark tests on, so choosing a checkpoint by it leaves the test unseen.
        Ties go to the later policy (trained longer). Returns whether best.pt was written.
        """
        score = self.selection_score()
        if self.best_score is not None and score < self.best_score:
            return False
        self.best_score = score
        with self.timers.time("checkpoint"):
            save_checkpoint(self.out / BEST_NAME, self._checkpoint(best_score=list(score)))
        logger.info("step %d: best.pt (score %s)", self.global_step, score)
        return True

    def _restore(self) -> None:
        ckpt = load_checkpoint(self.out / CHECKPOINT_NAME)
        ckpt.configs["dqn"] = saved = legacy_dqn_config(ckpt.configs.get("dqn", {}), ckpt.extra)
        # A caller that leaves a schedule to be planned (0) takes the plan the run was saved with.
        if self.dqn.exploration_steps == 0:
            self.dqn = dataclasses.replace(self.dqn, exploration_steps=saved.get("exploration_steps", 0))
        if self.dqn.final_learning_rate > 0 and self.dqn.lr_decay_steps == 0:
            self.dqn = dataclasses.replace(self.dqn, lr_decay_steps=saved.get("lr_decay_steps", 0))
        defaults = {name: dataclasses.asdict(type(c)()) for name, c in self._config_objects().items()}
        check_compatible(ckpt, task=self.task, configs=self.configs(), defaults=defaults)
        self._restore_replay(ckpt)
        self.vocab = Vocabulary.from_dict(ckpt.vocab)
        self.model.load_state_dict(ckpt.model)
        self.target.load_state_dict(ckpt.target)
        self.optimizer.load_state_dict(ckpt.optimizer)
        restore_rng(ckpt.rng, self.gen, self.np_rng)
        self.global_step = ckpt.counters["global_step"]
        self.episodes = ckpt.counters["episodes"]
        self.updates = ckpt.counters.get("updates", 0)
        self.elapsed_before = float(ckpt.extra.get("elapsed_seconds", 0.0))
        self.timers = Timers(ckpt.extra.get("timers"))
        self.init_from = ckpt.extra.get("init_from")
        self.run_info = self.run_info or ckpt.extra.get("run") or {}
        self.window.load(ckpt.extra.get("window") or {})
        self.running_at_save = list(ckpt.extra.get("running") or [])
        if (self.out / BEST_NAME).exists():  # it may be newer than checkpoint.pt, so its own score counts
            self.best_score = tuple(load_checkpoint(self.out / BEST_NAME).extra.get("best_score", ())) or None
        logger.info("resumed %s at step %d, episode %d", self.out, self.global_step, self.episodes)

    def _restore_replay(self, ckpt: Checkpoint) -> None:
        """Load the replay saved with ``ckpt``: replay.next.pt when the kill fell after checkpoint.pt, else replay.pt."""
        step = int(ckpt.counters["global_step"])
        nxt = self.out / REPLAY_NEXT_NAME
        if nxt.exists():
            try:
                if self.rb.load(nxt, obs_cls=EncodedObs) == step:
                    os.replace(nxt, self.out / REPLAY_NAME)
                    return self._check_replay(ckpt)
            except ReplayFormatError:
                logger.info("%s: an interrupted save left %s; using %s", self.out, nxt.name, REPLAY_NAME)
            nxt.unlink()  # the save that wrote it never reached checkpoint.pt
        try:
            tag = self.rb.load(self.out / REPLAY_NAME, obs_cls=EncodedObs)
        except ReplayFormatError as exc:
            raise CheckpointError(f"cannot resume from {self.out}: {exc}") from exc
        if tag is not None and tag != step:
            raise CheckpointError(f"{self.out}: replay.pt was saved at step {tag}, checkpoint.pt at {step}")
        return self._check_replay(ckpt)

    def _check_replay(self, ckpt: Checkpoint) -> None:
        if (self.rb.pos, len(self.rb)) != (ckpt.extra.get("replay_pos"), ckpt.extra.get("replay_len")):
            raise CheckpointError(f"{self.out}: replay.pt does not belong to checkpoint.pt (interrupted save?)")

    def elapsed(self) -> float:
        """Wall-clock seconds of the run, including before a resume."""
        return self.elapsed_before + time.perf_counter() - self._t0

    def plot(self) -> None:
        """Redraw learning_curve.png from metrics.jsonl."""
        title = f"{self.task}: {self.curriculum.kind} curriculum, augment={self.reward.augment}"
        plot_learning_curve(self.out / "metrics.jsonl", self.out / "learning_curve.png", title)
