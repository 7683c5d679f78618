"""The rollout actor of a Ray run: one browser, M pages, a policy copy, n-step transitions sent in batches.

An actor acts, the learner learns (Horgan et al. 2018, Ape-X, section 3). Each actor owns the
training envs the single-process trainer would make (``trainers.dqn.collect``: one env, or M
pages of one browser through ``gymnasium.make_vec``) and takes its episodes through the
trainer's own :class:`trainers.dqn.episodes.TrainingEpisodes`: the same seeds scheme, reward
augmentation (section 4.2) and n-step accumulator, so what it sends is what the one-process
loop would have stored.

Choices worth knowing:

- The vocabulary is the learner's. An actor keeps *raw* observations in its episodes and
  sends raw n-step transitions; the learner encodes them with its growing vocabulary, as
  the one-process trainer does, so word ids mean the same thing in the whole replay. To act,
  the actor encodes with the copy of the vocabulary that came with its policy snapshot,
  without growing it: a word the learner has not seen yet reads ``<unk>`` until the next
  snapshot (the same staleness as the weights').
- Seeds: actor ``a`` of ``N`` takes training episode indices ``base + a + N * j``
  (``RayConfig.episode_index``), disjoint between actors. The learner tells a fresh actor
  (first call, or after a restart) where its ``j`` stands, from the last batch it received,
  so a restarted actor reuses only the indices of episodes whose transitions were lost.
- Exploration: Ape-X's spread of epsilons over actors (``RayConfig.actor_eps``), on a base
  that follows the preset's annealed epsilon down to 0.4 and stays there: early on every actor
  explores as the one-process run does (one run each on click-button: a fixed 0.4 from step 0
  was at 55% greedy success at step 3000, this at 90-95%), later the spread does what the schedule did.
- Faults: an error inside :meth:`RolloutWorker.collect` (a browser that died, a page that
  hangs past the env's watchdog) ends the process, so Ray restarts the actor with a new
  browser (``max_restarts``); the batch it was building is the only loss.
"""

from __future__ import annotations

import logging
import os
import time
from typing import Any

import torch

from agent import QWeb, QWebConfig, Vocabulary, collate, encode_observation
from browser_env import env_id
from browser_env.actions import action_dict
from trainers.distributed.config import RayConfig
from trainers.dqn.collect import SingleEnv, VectorEnvs, make_training_envs
from trainers.dqn.episode import Episode
from trainers.dqn.episodes import TrainingEpisodes
from trainers.dqn.learner import behaviour_actions
from trainers.dqn.schedules import exploration_eps
from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig
from trainers.run.metrics import Timers
from trainers.run.seeding import seed_everything, train_seed

logger = logging.getLogger(__name__)

ACTOR_SEED_STRIDE = 7919
"""Spreads the actors' exploration generators (a prime, so no two actors of a run share one)."""


def raw_observation(obs: dict, grow: bool = True) -> dict:
    """The episodes' ``encode``: keep the observation as it is (the learner encodes it)."""
    return obs


class RolloutWorker:
    """One actor's browser, pages, policy copy and running episodes (wrapped in ``ray.remote`` by the learner).

    Args:
        task: task name.
        actor: this actor's index in ``[0, ray.num_actors)``.
        model_config: the network config (to build the policy copy).
        dqn: the learner config (n-step, gamma, exploration kind, seed).
        reward: the reward augmentation.
        curriculum: the curriculum config (kind ``none`` on Ray, ``config.refuse_unsupported``).
        ray_config: the run's Ray options.
        env_kwargs: extra arguments of the env.
        total_steps: the run's end (the exploration schedule reads it).
    """

    def __init__(self, task: str, actor: int, model_config: QWebConfig, dqn: DQNConfig, reward: RewardConfig,
                 curriculum: CurriculumConfig, ray_config: RayConfig, env_kwargs: dict[str, Any],
                 total_steps: int) -> None:
        torch.set_num_threads(1)  # one core per actor: its browser needs the rest
        self.task, self.actor, self.model_config, self.dqn = task, actor, model_config, dqn
        self.ray_config, self.env_kwargs, self.total_steps = ray_config, dict(env_kwargs), total_steps
        self.eps = ray_config.actor_eps(actor, 1.0)
        self.gen, np_rng = seed_everything(dqn.seed * ACTOR_SEED_STRIDE + actor + 1)
        self.timers = Timers()
        self.collector = TrainingEpisodes(dqn, reward, curriculum, np_rng, raw_observation, self.timers,
                                          where=f"ray actor {actor}")
        self.model = QWeb(model_config).eval()
        self.vocab = Vocabulary(max_size=model_config.vocab_size, min_count=model_config.min_word_count)
        self.version = -1
        self.envs: SingleEnv | VectorEnvs | None = None
        self.episodes: list[Episode | None] = []
        self.slot = 0
        self.base = 0
        self._acting: dict[int, tuple[dict, Any]] = {}  # env -> (the raw obs, its encoding)

    def ready(self) -> int:
        """The process id (the learner waits on it once, so a missing browser fails before the run)."""
        return os.getpid()

    def collect(self, snapshot: dict | None, steps: int, global_step: int, first_slot: int, base: int) -> dict:
        """Take ``steps`` env steps (summed over pages) and return their n-step transitions.

        Args:
            snapshot: the learner's latest policy (``version``, ``model``, ``vocab``), or None
                when this actor already has it.
            steps: env steps to take (a multiple of the pages, but for the last batch of a run).
            global_step: the learner's step count (logged only).
            first_slot: where this actor's episode count stands at the learner (read by a fresh actor).
            base: the first training episode index of this run part (``RayConfig.episode_index``).

        Returns:
            ``transitions`` (raw n-step ones), ``steps`` taken, ``episodes`` finished as
            ``(success, env reward, length)``, ``next_slot``, ``version`` acted with, ``timers``.
        """
        try:
            self.eps = self.ray_config.actor_eps(self.actor, exploration_eps(self.dqn, self.total_steps, global_step))
            return self._collect(snapshot, steps, first_slot, base)
        except Exception:  # noqa: BLE001 - any failure here means a browser or page we cannot trust
            logger.exception("ray actor %d failed at learner step %d; restarting it", self.actor, global_step)
            os._exit(1)  # a crash, not an exit: Ray restarts the actor (max_restarts), with a new browser

    def _collect(self, snapshot: dict | None, steps: int, first_slot: int, base: int) -> dict:
        t0 = time.perf_counter()
        if snapshot is not None and snapshot["version"] != self.version:
            self._load(snapshot)
        if self.envs is None:
            self._open(first_slot, base)
        envs, episodes = self.envs, self.episodes
        transitions: list[tuple] = []
        finished: list[tuple[bool, float, int]] = []
        taken = 0
        while taken < steps:
            with self.timers.time("act"), torch.no_grad():
                batch = collate([self._acting_encoding(i) for i in range(envs.num_envs)])
                q = self.model(batch)
                for i, ep in enumerate(episodes):
                    if ep.noops is not None:
                        q = ep.noops.exclude(q, ep.key, row=i)
                rows = behaviour_actions(q, self.dqn, self.eps, self.gen, batch)  # (M, 3)
            with self.timers.time("env"):
                results = envs.step([action_dict(row) for row in rows])
            for i, (row, result) in enumerate(zip(rows, results, strict=True)):
                if taken >= steps:  # the run's last batch ends inside this batched step: drop the rest
                    episodes[i] = None
                    continue
                done, ready = self.collector.advance(episodes[i], row, result)
                transitions.extend(ready)
                taken += 1
                if done:
                    ep = episodes[i]
                    finished.append((bool(result[4]["success"]), float(ep.reward), int(ep.length)))
                    episodes[i] = None
            self._start_ended()
        return {"actor": self.actor, "transitions": transitions, "steps": taken, "episodes": finished,
                "next_slot": self.slot, "version": self.version, "eps": self.eps,
                "seconds": time.perf_counter() - t0, "timers": dict(self.timers.seconds)}

    def _load(self, snapshot: dict) -> None:
        """Take the learner's policy snapshot: weights and the vocabulary they were trained with."""
        self.model.load_state_dict(snapshot["model"])
        self.vocab = Vocabulary.from_dict(snapshot["vocab"])
        self.version = int(snapshot["version"])
        self._acting.clear()

    def _open(self, first_slot: int, base: int) -> None:
        """Open the browser and its pages and start an episode in each."""
        self.slot, self.base = first_slot, base
        self.envs = make_training_envs(env_id(self.task), self.ray_config.envs_per_actor, self.env_kwargs)
        every = list(range(self.envs.num_envs))
        seeds = [self._seed(self.slot + k) for k in every]
        with self.timers.time("env"):
            probe = self.envs.reset(every, seeds, None)  # the first reset starts every page
        self.collector.read_goal(probe[0][1]["goal"])
        self.episodes = [None] * len(every)
        self._start_ended()

    def _seed(self, slot: int) -> int:
        return train_seed(self.dqn.seed, self.ray_config.episode_index(self.base, self.actor, slot))

    def _start_ended(self) -> None:
        """Start the next of this actor's episodes in every page whose episode ended (each on its own index)."""
        for i, ep in enumerate(self.episodes):
            if ep is not None:
                continue
            index = self.ray_config.episode_index(self.base, self.actor, self.slot)
            running = sum(e is not None for e in self.episodes)
            # TrainingEpisodes.start numbers the episode finished + running: make that our index.
            self.collector.start(self.envs, self.episodes, [i], step=0, finished=index - running)
            self.slot += 1

    def _acting_encoding(self, i: int) -> Any:
        """Page ``i``'s current observation encoded with the snapshot's vocabulary (not grown)."""
        raw = self.episodes[i].enc
        cached = self._acting.get(i)
        if cached is None or cached[0] is not raw:
            with self.timers.time("encode"):
                cached = (raw, encode_observation(raw, self.vocab, self.model_config, grow=False))
            self._acting[i] = cached
        return cached[1]

    def close(self) -> None:
        """Close the pages and the browser."""
        if self.envs is not None:
            self.envs.close()
            self.envs = None
