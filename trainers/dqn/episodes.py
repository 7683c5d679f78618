"""The DQN trainer's training episodes: how each starts, takes its steps, and comes back after a stop.

Episodes start on the run's training seeds (``trainers.run.seeding``) with the curriculum's
reset options (``trainers.dqn.schedules``); each env step is taken into its episode with the
reward augmentation of section 4.2 and turned into n-step transitions; a one-env run stopped
inside an episode replays it on resume. ``trainers.dqn.trainer.Trainer`` has one of these.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from agent import NoopMemory, page_key
from browser_env.actions import action_dict
from browser_env.rewards import potential_reward
from trainers.dqn.collect import SingleEnv, VectorEnvs
from trainers.dqn.episode import Episode
from trainers.dqn.learner import NStepAccumulator
from trainers.dqn.schedules import curriculum_options
from trainers.run.checkpoint import CheckpointError
from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig
from trainers.run.metrics import Timers
from trainers.run.seeding import train_seed


class TrainingEpisodes:
    """Starts, advances and brings back the training episodes of one run.

    Args:
        dqn: the learner config (seed, n_steps, gamma, no-op memory).
        reward: the reward augmentation.
        curriculum: the curriculum whose options each episode starts with.
        np_rng: the run's generator for curriculum draws.
        encode: ``encode(obs, grow=True)``, the trainer's observation encoder.
        timers: the run's timers (env time goes to ``env``).
        where: the run folder, named in errors.
    """

    def __init__(self, dqn: DQNConfig, reward: RewardConfig, curriculum: CurriculumConfig, np_rng: np.random.Generator,
                 encode: Callable[..., Any], timers: Timers, where: Path) -> None:
        self.dqn, self.reward, self.curriculum, self.np_rng = dqn, reward, curriculum, np_rng
        self.encode, self.timers, self.where = encode, timers, where
        self.n_goal, self.goal_end = 0, False

    def read_goal(self, goal: list[dict]) -> None:
        """Learn the task's goal shape from an episode's ``info["goal"]`` (goal simulation draws from it)."""
        self.n_goal = len(goal)
        # A page whose goal items leave out its submit (book-flight-form's Search) has one more
        # element to draw sub-goals from: its own end (trainers.dqn.schedules.curriculum_options).
        self.goal_end = not any(g.get("terminal") for g in goal)

    def plan(self, step: int) -> tuple[dict, float]:
        """Reset options and level of an episode started at ``step`` (trainers.dqn.schedules.curriculum_options)."""
        return curriculum_options(self.curriculum, step, self.n_goal, self.np_rng, end=self.goal_end)

    def start(self, envs: SingleEnv | VectorEnvs, episodes: list[Episode | None], which: list[int], step: int,
              finished: int) -> None:
        """Start the next training episodes in envs ``which`` (in order) with the curriculum's options.

        Episode ``i`` (started ``i``-th) gets the page seed ``train_seed(seed, i)``; the episodes
        running elsewhere were started before, so ``i`` counts them on top of the ``finished`` ones.
        """
        first = finished + sum(e is not None for e in episodes)
        seeds = {env: train_seed(self.dqn.seed, first + k) for k, env in enumerate(which)}
        plans = {env: self.plan(step) for env in which}
        started = self.reset_grouped(envs, plans, seeds)
        for env in which:
            obs, info = started[env]
            if self.curriculum.kind == "goal-sim" and len(info["goal"]) != self.n_goal:
                # This episode has another number of goal items: redraw the subset for it.
                self.read_goal(info["goal"])
                plans[env] = self.plan(step)
                obs, info = self.reset_grouped(envs, {env: plans[env]}, seeds)[env]
            episodes[env] = Episode(enc=self.encode(obs), potential=float(info["potential"]), level=plans[env][1],
                                    nstep=NStepAccumulator(self.dqn.n_steps, self.dqn.gamma),
                                    noops=self.noop_memory(), key=page_key(obs), seed=seeds[env],
                                    options=plans[env][0])

    def advance(self, ep: Episode, row: torch.Tensor, result: tuple, replay: bool = False) -> tuple[bool, list]:
        """Take one env step's result into its episode; returns (episode over, transitions ready to store).

        The step limit is a terminal failure (the env says terminated); truncated is a crash or
        a watchdog kill, whose next state is no state of the task: the episode's waiting
        transitions are dropped, never stored as a failure.
        """
        next_obs, reward, terminated, truncated, info = result
        done = terminated or truncated
        learn_reward = float(reward)
        if self.reward.augment:  # section 4.2
            learn_reward += potential_reward(ep.potential, float(info["potential"]), self.reward.gamma)
        ep.potential = float(info["potential"])
        if ep.noops is not None and not done:
            ep.noops.acted(ep.key, row.tolist())
            ep.key = page_key(next_obs)
            ep.noops.observe(ep.key)
        next_enc = ep.enc if done else self.encode(next_obs, grow=not replay)
        ready: list = []
        if truncated and not terminated:
            ep.nstep.pending.clear()
        else:
            ready = ep.nstep.add(ep.enc, row, learn_reward, next_enc, terminated)
        ep.enc = next_enc
        ep.reward += float(reward)
        ep.length += 1
        ep.actions.append([int(x) for x in row.tolist()])  # kept for a resume to replay
        return done, ready

    def resume(self, envs: SingleEnv | VectorEnvs, episodes: list[Episode | None], running: list[dict | None]) -> None:
        """Bring back the episode a stopped one-env run was inside (``running``, from its checkpoint).

        Same seed and same actions give the same pages (the env's contract), so the episode is
        reset and its actions replayed, through :meth:`advance` as when they were taken; what
        they stored then is in the replay already, and what waited for its n-step return waits
        again. The run then goes on as the uninterrupted one does (the vocabulary, saved after
        those steps, is not counted again; a waiting step's encoding can differ only where a word
        reached ``min_word_count`` later in the same episode).
        """
        for i, saved in enumerate(running):
            if saved is None or i >= len(episodes):
                continue
            (obs, info), = envs.reset([i], [int(saved["seed"])], saved["options"] or None)
            ep = Episode(enc=self.encode(obs, grow=False), potential=float(info["potential"]), level=float(saved["level"]),
                         nstep=NStepAccumulator(self.dqn.n_steps, self.dqn.gamma), noops=self.noop_memory(),
                         key=page_key(obs), seed=int(saved["seed"]), options=saved["options"])
            for action in saved["actions"]:
                done, _ = self.advance(ep, torch.tensor(action), envs.step([action_dict(action)])[0], replay=True)
                if done:
                    raise CheckpointError(f"{self.where}: replaying the running episode ended it early; the page "
                                          "does not give the same steps for the same seed and actions")
            episodes[i] = ep

    def noop_memory(self) -> NoopMemory | None:
        """A new episode's no-op (or loop) memory, when the config asks for one."""
        if self.dqn.avoid_loops or self.dqn.avoid_noops:
            return NoopMemory(loops=self.dqn.avoid_loops)
        return None

    def reset_grouped(self, envs: SingleEnv | VectorEnvs, plans: dict[int, tuple[dict, float]],
                       seeds: dict[int, int]) -> dict[int, tuple[dict, dict]]:
        """Reset each env of ``plans`` with its options: one reset call per distinct options."""
        out: dict[int, tuple[dict, dict]] = {}
        with self.timers.time("env"):
            while len(out) < len(plans):
                options = next(plans[i][0] for i in plans if i not in out)
                group = [i for i in plans if i not in out and plans[i][0] == options]
                for i, result in zip(group, envs.reset(group, [seeds[i] for i in group], options or None), strict=True):
                    out[i] = result
        return out
