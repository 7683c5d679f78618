"""Curriculum-DQN training of QWeb on one task (paper Algorithms 1 and 2, sections 4.2-4.3).

The loop reads top to bottom like CleanRL's ``dqn.py``: collect (one env step with the
behaviour policy), store, sample, update, sync target, log. One env, one browser page; or,
with ``DQNConfig.num_envs`` N > 1, N pages of one browser stepped together
(``trainers.dqn.collect``): one forward pass acts for all of them, and each env's step is then
stored and counted in env order as if it were its own step of the one-env loop.

Choices worth knowing:

- Gymnasium's contract, as the env keeps it: the step limit is part of the task here, so
  the env reports reaching it as ``terminated`` (a failure with reward -1, nothing to
  bootstrap); ``truncated`` means a crash or a watchdog kill cut the episode from outside,
  and its waiting transitions are dropped: the state after it is no state of the task.
- The next observation of a final step is never encoded: the target ignores it
  (``1 - done``), so the step's own observation is stored in its place.
- Reward augmentation (section 4.2) is applied here, not in the env, so the replay keeps
  what was learned from and the logged returns stay the env's sparse ones.
- Evaluations happen at the first episode end after each interval; checkpoints at the
  first moment after theirs when no env is inside an episode, so a resumed run starts
  exactly at an episode boundary with nothing half-done (no n-step transition waiting,
  no page mid-episode) and continues as the uninterrupted run does. With one env that is
  the episode end itself. With N envs, an env whose episode ends while a checkpoint is due
  waits (its page idles) until the others have ended theirs too; then the checkpoint is
  written and all N start new episodes. The checkpoint at the end of a run is written
  where the run stops: episodes still running there are dropped, and a later ``--resume``
  starts new ones.
- Counters count env steps summed over envs (``global_step``), so ``train_freq``,
  ``learning_starts``, ``target_update_interval``, the intervals and ``total_steps`` mean
  the same thing whatever ``num_envs`` is; the run stops at exactly ``total_steps``.
- Every periodic evaluation that scores at least as well as all before it (success, then
  mean reward; ties to the later one) also writes ``best.pt``, a full checkpoint of that
  moment. Evaluations use their own held-out block of seeds, so a benchmark that tests
  best.pt on its test block still tests on unseen episodes; the 20-episode evaluations are
  noisy, which is why benchmarks report both best.pt and the final checkpoint.
- Seeds: see ``trainers.run.seeding`` (training ``S * 1_000_000 + i``, evaluation a fixed
  held-out block above every training seed). Training episode ``i`` is the ``i``-th one
  started, whichever env it runs in.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from pathlib import Path
from typing import Any

import torch
from tqdm import tqdm

from agent import QWeb, QWebConfig, Vocabulary, collate, encode_observation
from browser_env import env_id
from browser_env.actions import action_dict
from trainers.dqn.collect import IDLE_ACTION, SingleEnv, VectorEnvs, make_training_envs
from trainers.dqn.episode import Episode, TrainResult
from trainers.dqn.episodes import TrainingEpisodes
from trainers.dqn.learner import Learner, behaviour_actions, qweb_td_loss
from trainers.dqn.overlap import Due, UpdateWorker
from trainers.dqn.schedules import check_curriculum, exploration_eps, learning_rate, legacy_dqn_config, resolve_schedules
from trainers.evaluation.batched import evaluate_on
from trainers.evaluation.policy import GreedyPolicy
from trainers.run.checkpoint import Checkpoint, CheckpointError, check_compatible, init_weights
from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig
from trainers.run.folder import BEST_NAME, RunFolder
from trainers.run.metrics import EpisodeWindow, MetricsWriter, Timers
from trainers.run.seeding import EVAL_SEED_BASE, capture_rng, restore_rng, seed_everything, train_seed
from trainers.run.stopping import StopRule

logger = logging.getLogger(__name__)


class Trainer:
    """One training run in a run folder; ``run()`` trains to ``total_steps``.

    Args:
        task: task name (``qweb/<task>-v0``).
        model_config: network and encoding config.
        dqn: learner config.
        reward: reward augmentation config.
        curriculum: curriculum config.
        total_steps: env steps to reach (counting steps before a resume).
        out_dir: run folder: metrics.jsonl, checkpoint.pt, replay.pt, learning_curve.png.
        resume: continue from ``out_dir/checkpoint.pt``.
        progress: show a tqdm bar.
        env_kwargs: extra arguments of the env (element_cap, ...).
    """

    def __init__(
        self,
        task: str,
        model_config: QWebConfig,
        dqn: DQNConfig,
        reward: RewardConfig,
        curriculum: CurriculumConfig,
        total_steps: int,
        out_dir: str | Path,
        resume: bool = False,
        progress: bool = True,
        env_kwargs: dict[str, Any] | None = None,
        init_from: str | Path | None = None,
        run_info: dict[str, Any] | None = None,
    ) -> None:
        """Build networks, optimizer and buffer; restore them when resuming.

        ``init_from``: a checkpoint whose vocabulary and weights a new run starts from
        (``checkpoint.grown_state``); its counters, replay and optimizer are not taken.
        ``run_info``: what ``qweb train`` needs to continue the run from its checkpoint alone
        (preset, task, trainer, element cap, ...), saved in every checkpoint.

        A new run saves its schedules in absolute env steps (``schedules.resolve_schedules``):
        a resume continues them to any later step and never re-plans them; a resume must be
        given the checkpoint's own configs (``run_folder.configs_from_checkpoint``).
        """
        self.task, self.model_config = task, model_config
        self.dqn = dqn if resume else resolve_schedules(dqn, int(total_steps))
        self.reward, self.curriculum = reward, curriculum
        self.total_steps, self.progress = int(total_steps), progress
        self.run_info = dict(run_info or {})
        self.env_kwargs = dict(env_kwargs or {})
        if dqn.num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, got {dqn.num_envs}")
        self.folder = RunFolder(out_dir)
        self.out = self.folder.out
        # Measured on 2 cores: a batch-64 update takes ~10x longer with 2 threads than with 1
        # (the threads fight each other and Chromium), so the default is 1.
        torch.set_num_threads(dqn.torch_threads)
        self.gen, self.np_rng = seed_everything(dqn.seed)
        self.vocab = Vocabulary(max_size=model_config.vocab_size, min_count=model_config.min_word_count)
        # A checkpoint written before the fused Adam keeps the implementation it was saved with.
        self.learner = Learner(QWeb(model_config), QWeb(model_config), self.dqn, qweb_td_loss)
        self.global_step = self.episodes = 0
        self.timers = Timers()
        self.elapsed_before = 0.0
        self.last_eval: dict[str, Any] = {}
        self.best_score: tuple[float, ...] | None = None
        self.stop = StopRule(dqn.stop_success, dqn.stop_evals, dqn.stop_start)  # early stopping on validation; restored on resume
        self.init_from = str(init_from) if init_from else None
        self.window = EpisodeWindow(100)  # restored on resume, so the logged means continue as they were
        self.running_at_save: list[dict | None] = []  # restored on resume (``resume_running``)
        self.pending_updates: Due = []  # overlap_updates: due, not yet applied; saved and restored
        self._episodes: list[Episode | None] = []
        if resume:
            self._restore()
            if init_from and str(init_from) != self.init_from:  # the same command may continue its run
                raise CheckpointError(f"--init-from {init_from}: the run in {self.out} started from "
                                      f"{self.init_from or 'scratch'}")
        elif init_from:
            self.vocab = Vocabulary.from_dict(init_weights(self.model, init_from))
            self.target.load_state_dict(self.model.state_dict())
        self.metrics = MetricsWriter(self.folder.metrics_path, resume_step=self.global_step if resume else None)
        self.collector = TrainingEpisodes(self.dqn, reward, curriculum, self.np_rng, self.encode, self.timers, self.out)

    # The learner's parts, by the names users of a trainer know them.
    model = property(lambda self: self.learner.model, doc="The online network (``Learner.model``).")
    target = property(lambda self: self.learner.target, doc="The target network.")
    optimizer = property(lambda self: self.learner.optimizer, doc="Adam over the online network.")
    rb = property(lambda self: self.learner.rb, doc="The replay buffer.")
    updates = property(lambda self: self.learner.updates, doc="Gradient steps taken so far.")

    # ------------------------------------------------------ run-folder state --
    def _config_objects(self) -> dict[str, Any]:
        """The run's frozen config dataclasses, by the name a checkpoint stores each under."""
        return {"model": self.model_config, "dqn": self.dqn, "reward": self.reward, "curriculum": self.curriculum}

    def configs(self) -> dict[str, dict[str, Any]]:
        """All configs as dicts, by name (saved in every checkpoint)."""
        return {name: dataclasses.asdict(c) for name, c in self._config_objects().items()}

    def save(self) -> None:
        """Write the replay and checkpoint.pt (``RunFolder.save``), then the learning curve."""
        self.folder.save(self._checkpoint(), self.rb)
        self.plot()

    def _checkpoint(self, **extra: Any) -> Checkpoint:
        """The run's state now, as a checkpoint (``extra`` added to its plain values)."""
        return Checkpoint(
            task=self.task, **self.learner.state(), vocab=self.vocab.to_dict(), configs=self.configs(),
            counters={"global_step": self.global_step, "episodes": self.episodes, "updates": self.updates},
            rng=capture_rng(self.gen, self.np_rng),
            extra={
                "replay_pos": self.rb.pos, "replay_len": len(self.rb), "elapsed_seconds": self.elapsed(),
                "timers": dict(self.timers.seconds), "total_steps": self.total_steps,
                "run": {**self.run_info, "steps": self.total_steps} if self.run_info else {},
                "window": self.window.state(),
                # One env: the episode the run stopped inside, replayed on resume (Trainer.resume_running).
                "running": [e.replay_state() if e is not None else None for e in self._episodes]
                if self.dqn.num_envs == 1 else [],
                **({"init_from": self.init_from} if self.init_from else {}),
                "stop_rule": self.stop.state(),
                **({"pending_updates": [list(u) for u in self.pending_updates]} if self.pending_updates else {}),
                **extra,
            },
        )

    def selection_score(self) -> tuple[float, float]:
        """What ranks the last evaluation for ``best.pt``: (success rate, mean reward)."""
        return float(self.last_eval["success_rate"]), float(self.last_eval["mean_reward"])

    def keep_best(self) -> bool:
        """Write best.pt when the last evaluation scores at least as well as every one before.

        The periodic evaluation runs on the validation block (``trainers.run.seeding``), never
        the test block, so choosing a checkpoint by it leaves the test unseen. Ties go to the
        later policy (trained longer). Returns whether best.pt was written.
        """
        score = self.selection_score()
        if self.best_score is not None and score < self.best_score:
            return False
        self.best_score = score
        with self.timers.time("checkpoint"):
            self.folder.save_best(self._checkpoint(best_score=list(score)))
        logger.info("step %d: %s (score %s)", self.global_step, BEST_NAME, score)
        return True

    def _restore(self) -> None:
        ckpt = self.folder.load()
        ckpt.configs["dqn"] = saved = legacy_dqn_config(ckpt.configs.get("dqn", {}), ckpt.extra)
        # A caller that leaves a schedule to be planned (0) takes the plan the run was saved with.
        if self.dqn.exploration_steps == 0:
            self.dqn = dataclasses.replace(self.dqn, exploration_steps=saved.get("exploration_steps", 0))
        if self.dqn.final_learning_rate > 0 and self.dqn.lr_decay_steps == 0:
            self.dqn = dataclasses.replace(self.dqn, lr_decay_steps=saved.get("lr_decay_steps", 0))
        self.learner.dqn = self.dqn
        defaults = {name: dataclasses.asdict(type(c)()) for name, c in self._config_objects().items()}
        check_compatible(ckpt, task=self.task, configs=self.configs(), defaults=defaults)
        self.folder.load_replay(self.rb, ckpt)
        self.vocab = Vocabulary.from_dict(ckpt.vocab)
        self.learner.load(ckpt.model, ckpt.target, ckpt.optimizer)
        restore_rng(ckpt.rng, self.gen, self.np_rng)
        self.global_step, self.episodes = ckpt.counters["global_step"], ckpt.counters["episodes"]
        self.learner.updates = ckpt.counters.get("updates", 0)
        self.elapsed_before = float(ckpt.extra.get("elapsed_seconds", 0.0))
        self.timers = Timers(ckpt.extra.get("timers"))
        self.init_from = ckpt.extra.get("init_from")
        self.run_info = self.run_info or ckpt.extra.get("run") or {}
        self.window.load(ckpt.extra.get("window") or {})
        self.running_at_save = list(ckpt.extra.get("running") or [])
        self.pending_updates = [(int(s), float(lr)) for s, lr in ckpt.extra.get("pending_updates") or []]
        self.best_score = self.folder.best_score()
        self.stop.load(ckpt.extra.get("stop_rule"))
        logger.info("resumed %s at step %d, episode %d", self.out, self.global_step, self.episodes)

    def elapsed(self) -> float:
        """Wall-clock seconds of the run, including before a resume."""
        return self.elapsed_before + time.perf_counter() - self._t0

    def plot(self) -> None:
        """Redraw learning_curve.png from metrics.jsonl."""
        self.folder.plot(f"{self.task}: {self.curriculum.kind} curriculum, augment={self.reward.augment}")

    # ---------------------------------------------------------------- pieces --
    def encode(self, obs: dict, grow: bool = True) -> Any:
        """Encode an observation, growing the vocabulary (training; not when replaying steps it has counted)."""
        with self.timers.time("encode"):
            return encode_observation(obs, self.vocab, self.model_config, grow=grow)

    def make_envs(self) -> SingleEnv | VectorEnvs:
        """The training env(s): ``gymnasium.make``, or ``gymnasium.make_vec`` for ``num_envs`` > 1."""
        return make_training_envs(env_id(self.task), self.dqn.num_envs, self.env_kwargs)

    def evaluate(self, envs: SingleEnv | VectorEnvs) -> dict[str, Any]:
        """Greedy evaluation on the held-out seeds (on pages of its own with several envs); logs ``eval/*``."""
        policy = GreedyPolicy(self.model, self.vocab, self.model_config, greedy=self.dqn.greedy,
                              avoid_noops=self.dqn.avoid_noops, avoid_loops=self.dqn.avoid_loops)
        with self.timers.time("eval"):
            result = evaluate_on(envs, policy, self.dqn.eval_episodes, EVAL_SEED_BASE, self.task)
        self.last_eval = {k: v for k, v in result.items() if k != "per_episode"} | {"global_step": self.global_step}
        self.metrics.write(
            self.global_step,
            {
                "eval/success_rate": result["success_rate"],
                "eval/mean_reward": result["mean_reward"],
                "eval/mean_steps": result["mean_steps"],
                "time/wall_seconds": round(self.elapsed(), 3),
            },
        )
        logger.info("step %d: eval success %.3f", self.global_step, result["success_rate"])
        return result

    # ------------------------------------------------------------------ loop --
    def run(self) -> TrainResult:  # noqa: C901 - the loop is meant to read in one piece
        """Train until ``total_steps`` env steps; checkpoint and evaluate along the way."""
        self._t0 = time.perf_counter()
        dqn, n = self.dqn, self.dqn.num_envs
        if self.stop.stopped_at is not None:  # a resume of a run its stop rule ended: nothing to do
            logger.info("the run in %s stopped early at step %d (dqn.stop_success)", self.out, self.stop.stopped_at)
            return self._result()
        envs = self.make_envs()
        bar = tqdm(total=self.total_steps, initial=self.global_step, unit="step", disable=not self.progress)
        worker = UpdateWorker(self.learner, self.timers) if dqn.overlap_updates else None
        try:
            every = list(range(n))
            with self.timers.time("env"):
                probe = envs.reset(every, [train_seed(dqn.seed, self.episodes + i) for i in every], None)
            self.collector.read_goal(probe[0][1]["goal"])
            check_curriculum(self.curriculum, self.task, probe[0][1]["goal"])
            next_eval = self._next_multiple(dqn.eval_interval)
            next_ckpt = self._next_multiple(dqn.checkpoint_interval)
            episodes: list[Episode | None] = [None] * n
            self._episodes = episodes  # what the last save records of the episodes still running
            if self.running_at_save:
                self.collector.resume(envs, episodes, self.running_at_save)
                self.running_at_save = []
            self.collector.start(envs, episodes, [i for i in every if episodes[i] is None], self.global_step,
                                 self.episodes)
            last: dict[str, float] = {}
            while self.global_step < self.total_steps and self.stop.stopped_at is None:
                # 1. collect: one step of the behaviour policy in every running env (Algorithm 2:
                # sample Cat(o)), one forward pass for all of them.
                eps = exploration_eps(dqn, self.total_steps, self.global_step)
                running = [i for i in every if episodes[i] is not None]
                with self.timers.time("act"), torch.no_grad():
                    batch = collate([episodes[i].enc for i in running])
                    q = self.model(batch)
                    for r, i in enumerate(running):
                        if episodes[i].noops is not None:
                            q = episodes[i].noops.exclude(q, episodes[i].key, row=r)
                    rows = behaviour_actions(q, dqn, eps, self.gen, batch)  # (len(running), 3)
                actions = [IDLE_ACTION] * n
                for i, row in zip(running, rows, strict=True):
                    actions[i] = action_dict(row)
                if worker is not None:  # the last batch's updates, while the browser steps (trainers.dqn.overlap)
                    worker.start(self.pending_updates)
                    self.pending_updates = []
                with self.timers.time("env"):
                    results = envs.step(actions)
                if worker is not None:
                    last = worker.join() or last
                ended = []
                for i, row in zip(running, rows, strict=True):
                    if self.global_step >= self.total_steps:
                        break  # the run ends inside this batched step; the other envs' steps are dropped
                    ep = episodes[i]
                    info = results[i][4]
                    # 2. store (as n-step transitions)
                    done, ready = self.collector.advance(ep, row, results[i])
                    for transition in ready:
                        self.rb.add(*transition)
                    self.global_step += 1
                    bar.update(1)
                    # 3-5. sample and update, sync target (with overlap_updates: during the next env step)
                    lr = learning_rate(dqn, self.total_steps, self.global_step)
                    if worker is None:
                        with self.timers.time("update"):
                            last = self.learner.after_step(self.global_step, lr) or last
                    else:
                        self.pending_updates.append((self.global_step, lr))
                    # 6. log
                    if self.global_step % dqn.log_interval == 0:
                        self.metrics.write(self.global_step, {
                            **self.window.summary(), **last,
                            "rollout/episodes": self.episodes,
                            "rollout/exploration_eps": eps if dqn.exploration == "epsilon" else None,
                            "train/learning_rate": self.optimizer.param_groups[0]["lr"],
                            "curriculum/p" if self.curriculum.kind != "goal-sim" else "curriculum/k_frac": ep.level,
                            "replay/size": len(self.rb),
                            "time/wall_seconds": round(self.elapsed(), 3),
                            "time/steps_per_second": round(self.global_step / max(self.elapsed(), 1e-9), 2),
                            **self.timers.as_metrics(),
                        })
                    if not done:
                        continue
                    self.episodes += 1
                    self.window.add(bool(info["success"]), ep.reward, ep.length)
                    episodes[i] = None
                    ended.append(i)
                    summary = self.window.summary()
                    bar.set_postfix(ep=self.episodes, success=f"{summary['rollout/success_rate']:.2f}",
                                    **({"eps": f"{eps:.2f}"} if dqn.exploration == "epsilon" else {}),
                                    **({"p": f"{ep.level:.2f}"} if self.curriculum.kind != "none" else {}))
                if not ended:
                    continue
                if worker is not None and self.global_step >= min(next_eval, next_ckpt):
                    last = worker.flush(self.pending_updates) or last  # evaluate and save the updated policy
                    self.pending_updates = []
                if dqn.eval_interval > 0 and self.global_step >= next_eval:
                    self.evaluate(envs)
                    self.keep_best()
                    next_eval = self._next_multiple(dqn.eval_interval)
                    if self.stop.observe(self.global_step, self.last_eval["success_rate"]):
                        self.metrics.write(self.global_step, {"train/stopped_early": self.global_step})
                        break  # episodes still running are dropped, as at the end of a run
                if dqn.checkpoint_interval > 0 and self.global_step >= next_ckpt:
                    if any(e is not None for e in episodes):
                        continue  # the ended envs wait until no episode runs (module docstring)
                    with self.timers.time("checkpoint"):
                        self.save()
                    next_ckpt = self._next_multiple(dqn.checkpoint_interval)
                self.collector.start(envs, episodes, [i for i in every if episodes[i] is None], self.global_step,
                                     self.episodes)
            if self.last_eval.get("global_step") != self.global_step:  # not just evaluated at an episode end
                self.evaluate(envs)
                self.keep_best()
            with self.timers.time("checkpoint"):
                self.save()
        finally:
            if worker is not None:
                worker.close()
            bar.close()
            envs.close()
        return self._result()

    def _result(self) -> TrainResult:
        return TrainResult(self.global_step, self.episodes, self.last_eval, dict(self.timers.seconds), str(self.out),
                           self.stop.stopped_at)

    def _next_multiple(self, interval: int) -> int:
        """The first multiple of ``interval`` above the current step."""
        if interval <= 0:
            return self.total_steps + 1
        return (self.global_step // interval + 1) * interval
