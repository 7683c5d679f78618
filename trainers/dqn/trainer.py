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

import logging
import time
from pathlib import Path
from typing import Any

import gymnasium
import torch
from tqdm import tqdm

from agent import (
    NoopMemory,
    QWeb,
    QWebConfig,
    Vocabulary,
    collate,
    encode_observation,
    page_key,
)
from browser_env import env_id
from browser_env.rewards import potential_reward
from trainers.dqn.collect import IDLE_ACTION, SingleEnv, VectorEnvs, make_training_envs
from trainers.dqn.episode import Episode, TrainResult
from trainers.dqn.learner import NStepAccumulator, behaviour_actions, set_learning_rate, sync_target, td_update
from trainers.dqn.replay import ReplayBuffer
from trainers.dqn.schedules import check_curriculum, curriculum_options, exploration_eps, learning_rate, resolve_schedules
from trainers.evaluation.policy import GreedyPolicy
from trainers.evaluation.rollout import run_episodes
from trainers.run.checkpoint import CheckpointError, init_weights
from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig
from trainers.run.folder import RunFolder
from trainers.run.metrics import EpisodeWindow, MetricsWriter, Timers
from trainers.run.seeding import EVAL_SEED_BASE, seed_everything, train_seed

logger = logging.getLogger(__name__)


class Trainer(RunFolder):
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
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        # Measured on 2 cores: a batch-64 update takes ~10x longer with 2 threads than with 1
        # (the threads fight each other and Chromium), so the default is 1.
        torch.set_num_threads(dqn.torch_threads)
        self.gen, self.np_rng = seed_everything(dqn.seed)
        self.vocab = Vocabulary(max_size=model_config.vocab_size, min_count=model_config.min_word_count)
        self.model = QWeb(model_config)
        self.target = QWeb(model_config)
        self.target.load_state_dict(self.model.state_dict())
        self.target.requires_grad_(False)
        # The fused kernel: one pass over each tensor instead of ~10 (measured on 2 cores: 0.7 ms
        # a step instead of 6-8 ms, most of it the 20000-row embedding table). A checkpoint
        # written before keeps the implementation it was saved with (Adam.load_state_dict).
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=dqn.learning_rate, fused=True)
        self.rb = ReplayBuffer(dqn.buffer_size, seed=dqn.seed)
        self.global_step = self.episodes = self.updates = 0
        self.timers = Timers()
        self.elapsed_before = 0.0
        self.last_eval: dict[str, Any] = {}
        self.best_score: tuple[float, ...] | None = None
        self.init_from = str(init_from) if init_from else None
        self.window = EpisodeWindow(100)  # restored on resume, so the logged means continue as they were
        self.running_at_save: list[dict | None] = []  # restored on resume (``resume_running``)
        self._episodes: list[Episode | None] = []
        if resume:
            self._restore()
            if init_from and str(init_from) != self.init_from:  # the same command may continue its run
                raise CheckpointError(f"--init-from {init_from}: the run in {self.out} started from "
                                      f"{self.init_from or 'scratch'}")
        elif init_from:
            self.vocab = Vocabulary.from_dict(init_weights(self.model, init_from))
            self.target.load_state_dict(self.model.state_dict())
        self.metrics = MetricsWriter(self.out / "metrics.jsonl", resume_step=self.global_step if resume else None)

    # ---------------------------------------------------------------- pieces --
    def encode(self, obs: dict, grow: bool = True) -> Any:
        """Encode an observation, growing the vocabulary (training; not when replaying steps it has counted)."""
        with self.timers.time("encode"):
            return encode_observation(obs, self.vocab, self.model_config, grow=grow)

    def make_envs(self) -> SingleEnv | VectorEnvs:
        """The training env(s): ``gymnasium.make``, or ``gymnasium.make_vec`` for ``num_envs`` > 1."""
        return make_training_envs(env_id(self.task), self.dqn.num_envs, self.env_kwargs)

    def _read_goal(self, goal: list[dict]) -> None:
        """Learn the task's goal shape from an episode's ``info["goal"]`` (goal simulation draws from it)."""
        self.n_goal = len(goal)
        # A page whose goal items leave out its submit (book-flight-form's Search) has one more
        # element to draw sub-goals from: its own end (trainers.dqn.schedules.curriculum_options).
        self.goal_end = not any(g.get("terminal") for g in goal)

    def _curriculum_plan(self) -> tuple[dict, float]:
        """Reset options and level of the next training episode (trainers.dqn.schedules.curriculum_options)."""
        return curriculum_options(self.curriculum, self.global_step, self.n_goal, self.np_rng, end=self.goal_end)

    def start_episodes(self, envs: SingleEnv | VectorEnvs, episodes: list[Episode | None], which: list[int]) -> None:
        """Start the next training episodes in envs ``which`` (in order) with the curriculum's options.

        Episode ``i`` (started ``i``-th) gets the page seed ``train_seed(seed, i)``; the episodes
        running elsewhere were started before, so ``i`` counts them on top of those finished.
        """
        first = self.episodes + sum(e is not None for e in episodes)
        seeds = {env: train_seed(self.dqn.seed, first + k) for k, env in enumerate(which)}
        plans = {env: self._curriculum_plan() for env in which}
        started = self._reset_grouped(envs, plans, seeds)
        for env in which:
            obs, info = started[env]
            if self.curriculum.kind == "goal-sim" and len(info["goal"]) != self.n_goal:
                # This episode has another number of goal items: redraw the subset for it.
                self._read_goal(info["goal"])
                plans[env] = self._curriculum_plan()
                obs, info = self._reset_grouped(envs, {env: plans[env]}, seeds)[env]
            episodes[env] = Episode(enc=self.encode(obs), potential=float(info["potential"]), level=plans[env][1],
                                    nstep=NStepAccumulator(self.dqn.n_steps, self.dqn.gamma),
                                    noops=self._noop_memory(), key=page_key(obs), seed=seeds[env],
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
        ep.actions.append([int(x) for x in row.tolist()])
        return done, ready

    def resume_running(self, envs: SingleEnv | VectorEnvs, episodes: list[Episode | None]) -> None:
        """Bring back the episode a stopped one-env run was inside (``running`` in its checkpoint).

        Same seed and same actions give the same pages (the env's contract), so the episode is
        reset and its actions replayed, through :meth:`advance` as when they were taken; what
        they stored then is in the replay already, and what waited for its n-step return waits
        again. The run then goes on as the uninterrupted one does (the vocabulary, saved after
        those steps, is not counted again; a waiting step's encoding can differ only where a word
        reached ``min_word_count`` later in the same episode).
        """
        for i, saved in enumerate(self.running_at_save):
            if saved is None or i >= len(episodes):
                continue
            (obs, info), = envs.reset([i], [int(saved["seed"])], saved["options"] or None)
            ep = Episode(enc=self.encode(obs, grow=False), potential=float(info["potential"]), level=float(saved["level"]),
                         nstep=NStepAccumulator(self.dqn.n_steps, self.dqn.gamma), noops=self._noop_memory(),
                         key=page_key(obs), seed=int(saved["seed"]), options=saved["options"])
            for action in saved["actions"]:
                step = {"element": action[0], "kind": action[1], "field": action[2]}
                done, _ = self.advance(ep, torch.tensor(action), envs.step([step])[0], replay=True)
                if done:
                    raise CheckpointError(f"{self.out}: replaying the running episode ended it early; the page "
                                          "does not give the same steps for the same seed and actions")
            episodes[i] = ep
        self.running_at_save = []

    def _noop_memory(self) -> NoopMemory | None:
        """A new episode's no-op (or loop) memory, when the config asks for one."""
        if self.dqn.avoid_loops or self.dqn.avoid_noops:
            return NoopMemory(loops=self.dqn.avoid_loops)
        return None

    def _reset_grouped(self, envs: SingleEnv | VectorEnvs, plans: dict[int, tuple[dict, float]],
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

    def evaluate(self, env: gymnasium.Env) -> dict[str, Any]:
        """Greedy evaluation on the held-out seeds; logs ``eval/*``."""
        policy = GreedyPolicy(self.model, self.vocab, self.model_config, greedy=self.dqn.greedy,
                              avoid_noops=self.dqn.avoid_noops, avoid_loops=self.dqn.avoid_loops)
        with self.timers.time("eval"):
            result = run_episodes(env, policy, self.dqn.eval_episodes, EVAL_SEED_BASE)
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
        envs = self.make_envs()
        bar = tqdm(total=self.total_steps, initial=self.global_step, unit="step", disable=not self.progress)
        try:
            every = list(range(n))
            with self.timers.time("env"):
                probe = envs.reset(every, [train_seed(dqn.seed, self.episodes + i) for i in every], None)
            self._read_goal(probe[0][1]["goal"])
            check_curriculum(self.curriculum, self.task, probe[0][1]["goal"])
            next_eval = self._next_multiple(dqn.eval_interval)
            next_ckpt = self._next_multiple(dqn.checkpoint_interval)
            episodes: list[Episode | None] = [None] * n
            self._episodes = episodes  # what the last save records of the episodes still running
            if self.running_at_save:
                self.resume_running(envs, episodes)
            self.start_episodes(envs, episodes, [i for i in every if episodes[i] is None])
            last: dict[str, float] = {}
            while self.global_step < self.total_steps:
                # 1. collect: one step of the behaviour policy in every running env (Algorithm 2:
                # sample Cat(o)), one forward pass for all of them.
                eps = exploration_eps(dqn, self.total_steps, self.global_step)
                running = [i for i in every if episodes[i] is not None]
                with self.timers.time("act"), torch.no_grad():
                    q = self.model(collate([episodes[i].enc for i in running]))
                    for r, i in enumerate(running):
                        if episodes[i].noops is not None:
                            q = episodes[i].noops.exclude(q, episodes[i].key, row=r)
                    rows = behaviour_actions(q, dqn, eps, self.gen)  # (len(running), 3)
                actions = [IDLE_ACTION] * n
                for i, row in zip(running, rows, strict=True):
                    actions[i] = {"element": int(row[0]), "kind": int(row[1]), "field": int(row[2])}
                with self.timers.time("env"):
                    results = envs.step(actions)
                ended = []
                for i, row in zip(running, rows, strict=True):
                    if self.global_step >= self.total_steps:
                        break  # the run ends inside this batched step; the other envs' steps are dropped
                    ep = episodes[i]
                    info = results[i][4]
                    # 2. store (as n-step transitions)
                    done, ready = self.advance(ep, row, results[i])
                    for transition in ready:
                        self.rb.add(*transition)
                    self.global_step += 1
                    bar.update(1)
                    # 3-4. sample and update
                    if self.global_step >= dqn.learning_starts and self.global_step % dqn.train_freq == 0:
                        with self.timers.time("update"):
                            set_learning_rate(self.optimizer, learning_rate(dqn, self.total_steps, self.global_step))
                            for _ in range(dqn.gradient_steps):
                                last = td_update(self.model, self.target, self.optimizer, self.rb, dqn)
                                self.updates += 1
                    # 5. sync target
                    if self.global_step % dqn.target_update_interval == 0:
                        sync_target(self.model, self.target, dqn.tau)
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
                if dqn.eval_interval > 0 and self.global_step >= next_eval:
                    self.evaluate(envs.eval_env())
                    self.keep_best()
                    next_eval = self._next_multiple(dqn.eval_interval)
                if dqn.checkpoint_interval > 0 and self.global_step >= next_ckpt:
                    if any(e is not None for e in episodes):
                        continue  # the ended envs wait until no episode runs (module docstring)
                    with self.timers.time("checkpoint"):
                        self.save()
                    next_ckpt = self._next_multiple(dqn.checkpoint_interval)
                self.start_episodes(envs, episodes, [i for i in every if episodes[i] is None])
            if self.last_eval.get("global_step") != self.global_step:  # not just evaluated at an episode end
                self.evaluate(envs.eval_env())
                self.keep_best()
            with self.timers.time("checkpoint"):
                self.save()
        finally:
            bar.close()
            envs.close()
        return TrainResult(self.global_step, self.episodes, self.last_eval, dict(self.timers.seconds), str(self.out))

    def _next_multiple(self, interval: int) -> int:
        """The first multiple of ``interval`` above the current step."""
        if interval <= 0:
            return self.total_steps + 1
        return (self.global_step // interval + 1) * interval
