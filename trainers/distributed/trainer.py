"""The learner loop of a Ray run (``qweb train --ray``): actors collect, the learner stores, updates and checkpoints.

The run is the single-process trainer's (``trainers.dqn.trainer.Trainer``) with its collection
moved out: a :class:`RayTrainer` *has* a ``Trainer`` for everything but the env steps (its
learner, replay, vocabulary, counters, run folder, best.pt, stop rule and resume) and ``N``
Ray actors (``trainers.distributed.actor``) for the env steps. The loop reads top to bottom:
wait for any actor's batch, hand that actor its next batch at once (it steps its pages while
the learner works), store the batch, then for each of its env steps the updates and target
syncs the one-process loop would do there (``Learner.after_step``: the replay ratio of the
preset holds, so its schedules mean the same), publish a policy snapshot every
``sync_interval`` updates, log, evaluate on the validation block, checkpoint.

Choices worth knowing:

- Each actor has one batch outstanding at a time: an actor whose batch waits for the learner
  does not run ahead, so a learner slower than its actors slows them instead of letting the
  replay ratio fall (Ape-X lets it fall; this keeps the preset's meaning).
- The run ends at exactly ``total_steps`` env steps: the last batches ask for what is left.
- Faults: a batch lost to an actor that died (Ray's ``RayActorError``) is not counted; the
  learner waits for Ray to restart that actor (``max_restarts``) without holding the others,
  sends it the policy again and goes on. Counters, replay and schedules are the learner's
  and are untouched.
- Checkpoints are ``Trainer``'s (``RunFolder``: checkpoint.pt and replay.pt, best.pt on the
  validation block), plus ``extra["ray"]``: each actor's episode count and the run's
  restarts. ``--resume`` continues from there with the replay, networks, optimizer, counters
  and vocabulary exact; the episodes the actors were inside are dropped and new actors start
  past every training index already used. A Ray run is not bit-reproducible: which actor's
  batch the learner takes first depends on timing.
"""

from __future__ import annotations

import logging
import math
import os
import time
from pathlib import Path
from typing import Any

import gymnasium
from tqdm import tqdm

from agent import QWebConfig
from browser_env import env_id
from trainers.distributed.actor import RolloutWorker
from trainers.distributed.config import RayConfig, import_ray, refuse_unsupported
from trainers.distributed.learning import PolicyCopy, learner_device, place_learner
from trainers.dqn.episode import TrainResult
from trainers.dqn.schedules import learning_rate
from trainers.dqn.trainer import Trainer
from trainers.evaluation.policy import GreedyPolicy
from trainers.evaluation.rollout import run_episodes
from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig
from trainers.run.seeding import EVAL_SEED_BASE

logger = logging.getLogger(__name__)


class RayTrainer:
    """One training run whose env steps come from Ray actors; ``run()`` trains to ``total_steps``.

    Takes the arguments of ``trainers.dqn.trainer.Trainer`` (same meaning), plus:

    Args:
        ray_config: how many actors, pages, which cluster (``RayConfig``).
    """

    def __init__(self, task: str, model_config: QWebConfig, dqn: DQNConfig, reward: RewardConfig,
                 curriculum: CurriculumConfig, total_steps: int, out_dir: str | Path, resume: bool = False,
                 progress: bool = True, env_kwargs: dict[str, Any] | None = None, init_from: str | Path | None = None,
                 run_info: dict[str, Any] | None = None, ray_config: RayConfig | None = None) -> None:
        refuse_unsupported((run_info or {}).get("trainer", "dqn"), curriculum)
        self.ray = import_ray()
        self.config = ray_config or RayConfig()
        self.core = Trainer(task, model_config, dqn, reward, curriculum, total_steps, out_dir, resume=resume,
                            progress=False, env_kwargs=env_kwargs, init_from=init_from, run_info=run_info)
        self.progress = progress
        self.device = learner_device()
        place_learner(self.core.learner, self.device)
        self.policy = PolicyCopy(self.core.model)
        n = self.config.num_actors
        self.next_slot, self.base, self.restarts = [0] * n, 0, 0
        if resume:
            self._restore_ray(self.core.folder.load().extra.get("ray") or {})
        self.actors: list[Any] = []
        self._started_ray = False

    # The run's state, by the names a Trainer has.
    global_step = property(lambda self: self.core.global_step, doc="Env steps stored so far.")
    episodes = property(lambda self: self.core.episodes, doc="Training episodes finished so far.")
    best_score = property(lambda self: self.core.best_score, doc="The score best.pt was kept for.")
    out = property(lambda self: self.core.out, doc="The run folder.")

    def _restore_ray(self, saved: dict[str, Any]) -> None:
        """New actors start past every training episode index the saved run used (any number of actors)."""
        old = RayConfig(num_actors=int(saved.get("num_actors", 1)))
        used = [old.episode_index(int(saved.get("base", 0)), a, s - 1)
                for a, s in enumerate(saved.get("next_slot", [])) if s > 0]
        self.base = max(used) + 1 if used else int(saved.get("base", 0))
        self.restarts = int(saved.get("restarts", 0))

    def _ray_state(self) -> dict[str, Any]:
        return {"num_actors": self.config.num_actors, "base": self.base, "next_slot": list(self.next_slot),
                "restarts": self.restarts, "config": self.config.as_dict()}

    def save(self) -> None:
        """checkpoint.pt and replay.pt through the run folder (``RunFolder.save``), with ``extra["ray"]``."""
        core = self.core
        with core.timers.time("checkpoint"):
            core.folder.save(core._checkpoint(ray=self._ray_state()), core.rb)
            core.plot()

    # ----------------------------------------------------------------- Ray --
    def _connect(self) -> None:
        """Join ``address``, or start a local instance with a CPU slot for every actor."""
        if self.ray.is_initialized():
            return
        cfg = self.config
        if cfg.address is None:
            cpus = cfg.local_cpus or max(os.cpu_count() or 1, math.ceil(cfg.num_actors * cfg.actor_cpus))
            self.ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=True)
        else:
            self.ray.init(address=cfg.address, include_dashboard=False)
        self._started_ray = True

    def _spawn(self) -> None:
        core, cfg = self.core, self.config
        remote = self.ray.remote(RolloutWorker).options(num_cpus=cfg.actor_cpus, max_restarts=cfg.max_restarts,
                                                        max_task_retries=0)
        self.actors = [remote.remote(core.task, a, core.model_config, core.dqn, core.reward, core.curriculum, cfg,
                                     core.env_kwargs, core.total_steps) for a in range(cfg.num_actors)]
        self.ray.get([actor.ready.remote() for actor in self.actors])

    def _publish(self) -> None:
        """Put a fresh policy snapshot in the object store; every actor gets it with its next batch."""
        self.snapshot = self.ray.put(self.policy.refresh(self.core.vocab))
        self.published_at = self.core.updates

    def _submit(self, a: int) -> None:
        """Ask actor ``a`` for its next batch: at most what the run has left to collect."""
        left = self.core.total_steps - self.core.global_step - self.in_hand - sum(self.asked)
        pages = self.config.envs_per_actor
        steps = min(math.ceil(self.config.batch_steps / pages) * pages, left)
        if steps <= 0 or self.core.stop.stopped_at is not None:
            return
        fresh = self.sent_version[a] != self.policy.version
        ref = self.actors[a].collect.remote(self.snapshot if fresh else None, steps, self.core.global_step,
                                            self.next_slot[a], self.base)
        self.sent_version[a] = self.policy.version
        self.asked[a] = steps
        self.pending[ref] = ("batch", a)

    def _lost(self, a: int, exc: Exception) -> None:
        """Actor ``a``'s batch died with it: wait (without blocking) for Ray to restart it."""
        self.restarts += 1
        self.asked[a], self.sent_version[a] = 0, -1
        logger.warning("ray actor %d died (%s); its unsent transitions are lost, waiting for its restart", a,
                       type(exc).__name__)
        self.pending[self.actors[a].ready.options(max_task_retries=-1).remote()] = ("ready", a)

    # ------------------------------------------------------------ learning --
    def store(self, batch: dict[str, Any]) -> dict[str, float]:
        """Encode and store a batch's transitions, count its steps and episodes, and do their updates."""
        core, dqn = self.core, self.core.dqn
        encoded: dict[int, Any] = {}  # one encoding per observation object of the batch (pickle keeps sharing)

        def encode(obs: dict) -> Any:
            if id(obs) not in encoded:
                encoded[id(obs)] = core.encode(obs)
            return encoded[id(obs)]

        for obs, row, ret, next_obs, done in batch["transitions"]:
            core.rb.add(encode(obs), row, ret, encode(next_obs), done)
        for success, reward, length in batch["episodes"]:
            core.episodes += 1
            core.window.add(success, reward, length)
        last: dict[str, float] = {}
        for _ in range(batch["steps"]):
            core.global_step += 1
            with core.timers.time("update"):
                last = core.learner.after_step(core.global_step, learning_rate(dqn, core.total_steps, core.global_step)) \
                    or last
            if core.updates - self.published_at >= self.config.sync_interval:
                self._publish()
            if core.global_step % dqn.log_interval == 0:
                self._log(last)
        return last

    def _log(self, last: dict[str, float]) -> None:
        core = self.core
        core.metrics.write(core.global_step, {
            **core.window.summary(), **last, "rollout/episodes": core.episodes,
            "train/learning_rate": core.optimizer.param_groups[0]["lr"], "replay/size": len(core.rb),
            "ray/actor_restarts": self.restarts, "ray/policy_version": self.policy.version,
            "time/wall_seconds": round(core.elapsed(), 3),
            "time/steps_per_second": round(core.global_step / max(core.elapsed(), 1e-9), 2),
            **core.timers.as_metrics(),
        })

    def evaluate(self, env: gymnasium.Env) -> dict[str, Any]:
        """Greedy evaluation of the current policy on the validation block (on its CPU copy); logs ``eval/*``."""
        core, dqn = self.core, self.core.dqn
        self._publish()  # the policy evaluated is the one the actors get next
        policy = GreedyPolicy(self.policy.model, core.vocab, core.model_config, greedy=dqn.greedy,
                              avoid_noops=dqn.avoid_noops, avoid_loops=dqn.avoid_loops)
        with core.timers.time("eval"):
            result = run_episodes(env, policy, dqn.eval_episodes, EVAL_SEED_BASE)
        core.last_eval = {k: v for k, v in result.items() if k != "per_episode"} | {"global_step": core.global_step}
        core.metrics.write(core.global_step, {
            "eval/success_rate": result["success_rate"], "eval/mean_reward": result["mean_reward"],
            "eval/mean_steps": result["mean_steps"], "time/wall_seconds": round(core.elapsed(), 3)})
        logger.info("step %d: eval success %.3f", core.global_step, result["success_rate"])
        core.keep_best()
        return result

    # ------------------------------------------------------------------ loop --
    def run(self) -> TrainResult:
        """Train until ``total_steps`` env steps; evaluate and checkpoint along the way."""
        core, dqn, n = self.core, self.core.dqn, self.config.num_actors
        core._t0 = time.perf_counter()  # Trainer.elapsed counts from here
        if core.stop.stopped_at is not None:
            return core._result()
        self._connect()
        eval_env = gymnasium.make(env_id(core.task), **core.env_kwargs)
        bar = tqdm(total=core.total_steps, initial=core.global_step, unit="step", disable=not self.progress)
        self.pending: dict[Any, tuple[str, int]] = {}
        self.asked, self.sent_version, self.in_hand = [0] * n, [-1] * n, 0
        try:
            self._spawn()
            self._publish()
            for a in range(n):
                self._submit(a)
            next_eval, next_ckpt = core._next_multiple(dqn.eval_interval), core._next_multiple(dqn.checkpoint_interval)
            while self.pending:
                (ref,), _ = self.ray.wait(list(self.pending), num_returns=1)
                kind, a = self.pending.pop(ref)
                try:
                    batch = self.ray.get(ref)
                except self.ray.exceptions.RayActorError as exc:
                    if kind == "ready":
                        raise RuntimeError(f"ray actor {a} could not be restarted (max_restarts "
                                           f"{self.config.max_restarts})") from exc
                    self._lost(a, exc)
                    continue
                if kind == "ready":  # back after a restart
                    self._submit(a)
                    continue
                self.asked[a], self.next_slot[a], self.in_hand = 0, int(batch["next_slot"]), int(batch["steps"])
                self._submit(a)  # the actor steps its pages while the learner works
                before = core.global_step
                self.store(batch)
                self.in_hand = 0
                bar.update(core.global_step - before)
                if dqn.eval_interval > 0 and core.global_step >= next_eval:
                    self.evaluate(eval_env)
                    next_eval = core._next_multiple(dqn.eval_interval)
                    if core.stop.observe(core.global_step, core.last_eval["success_rate"]):
                        core.metrics.write(core.global_step, {"train/stopped_early": core.global_step})
                        break
                if dqn.checkpoint_interval > 0 and core.global_step >= next_ckpt:
                    self.save()
                    next_ckpt = core._next_multiple(dqn.checkpoint_interval)
            if core.last_eval.get("global_step") != core.global_step:
                self.evaluate(eval_env)
            self.save()
        finally:
            bar.close()
            self._stop_actors()
            eval_env.close()
            core.metrics.close()
        return core._result()

    def _stop_actors(self) -> None:
        """End the actors (and their browsers); shut down a Ray instance this run started."""
        for actor in self.actors:
            try:
                self.ray.get(actor.close.remote(), timeout=30)
            except Exception:  # noqa: BLE001 - an actor that cannot close is killed below all the same
                logger.info("a ray actor did not close its browser; killing it")
            self.ray.kill(actor, no_restart=True)
        self.actors = []
        if self._started_ray:
            self.ray.shutdown()
            self._started_ray = False
