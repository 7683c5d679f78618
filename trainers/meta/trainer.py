"""MetaQWeb: QWeb trained on tasks that RRND and a frozen INET make up (paper section 5.2, Algorithm 3).

Each training episode of :class:`MetaTaskEnv` (the paper's ENV_DR):

1. resets the web page on the episode's seed and runs RRND (``trainers.meta.rrnd``) on it: the
   final element tree is the goal G, its trajectory P;
2. INET reads an instruction I off G: for every key of the task, the (element, attribute)
   it points at gives the value. Those elements are the goal's *relevant elements*;
3. resets the page again on the same seed (the initial state D0) and shows the agent I
   instead of the page's own instruction; the agent's type actions type I's values;
4. judges every step against G: the potential is the share of relevant elements whose
   attribute on the agent's page equals (tokenised) its value in G, and the episode, ended
   by the page (its submit) or the step limit, succeeds when all of them hold. The page's
   own reward and success are ignored.

The dense reward R1 = gamma * (potential' - potential) of the trajectory's goal is added by
the DQN trainer's reward augmentation (``RewardConfig.augment``, forced on), so the whole
``trainers.dqn.trainer.Trainer`` loop, replay, checkpoints, metrics, curves and ``--resume`` are
reused as they are. :class:`MetaTrainer` evaluates the greedy policy both on INET's tasks
(held-out seeds) and on the original environment. Nothing here calls the task's oracle;
curricula (which need it) are refused.

The meta env is registered as ``qweb/meta.<task>-v0`` (task id ``meta:<task>``).
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import register, registry

from browser_env import bundled_tasks, env_id
from browser_env.rewards import potential_reward, task_reward
from trainers.dqn.trainer import Trainer
from trainers.evaluation.policy import GreedyPolicy
from trainers.evaluation.rollout import run_episodes
from trainers.meta.inet_trainer import Instructor, load_inet
from trainers.meta.instruction_env import value_correct
from trainers.meta.rrnd import run_rrnd, set_typed_fields, task_knowledge
from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig
from trainers.run.seeding import EVAL_SEED_BASE

logger = logging.getLogger(__name__)

META_PREFIX = "meta:"


def meta_task(task: str) -> str:
    """The task id of the meta env of ``task`` (``env_id`` turns it into ``qweb/meta.<task>-v0``)."""
    return META_PREFIX + task


def locator(i: int, elements: tuple[dict, ...]) -> tuple:
    """A key that finds element ``i`` again in another episode of the same page: its id, else its tag path."""
    el = elements[i]
    if el.get("id"):
        return ("id", el["id"])
    by_ref = {e["ref"]: j for j, e in enumerate(elements)}
    path, j = [], i
    while j is not None:
        e = elements[j]
        siblings = [o["ref"] for o in elements if o["parent"] == e["parent"] and o["tag"] == e["tag"]]
        path.append((e["tag"], siblings.index(e["ref"])))
        j = by_ref.get(e["parent"])
    return ("path", tuple(reversed(path)))


@dataclass(frozen=True)
class MetaGoal:
    """One relevant element of a generated goal: where INET read a key's value."""

    key: str
    """Instruction key."""
    value: str
    """The value INET generated (the attribute in the goal tree)."""
    where: tuple
    """``locator`` of the element."""
    attribute: str
    """Attribute name."""


def satisfied(elements: tuple[dict, ...], goals: list[MetaGoal]) -> list[bool]:
    """Per goal, whether the page's element holds the goal's value (tokenised, as INET is judged)."""
    index = {locator(i, elements): i for i in range(len(elements))}
    out = []
    for g in goals:
        i = index.get(g.where)
        out.append(i is not None and value_correct(str(elements[i].get(g.attribute, "")), [g.value]))
    return out


class MetaTaskEnv(gym.Env):
    """A web task whose instruction and goal come from RRND and a frozen INET (module docstring).

    Args:
        task: the bundled task whose page is used.
        inet: an INET checkpoint path, or an ``Instructor``.
        element_cap: most DOM elements observed.
        dense_reward: add gamma * (potential' - potential) to the reward here (the trainer
            adds it itself through reward augmentation, so it is off by default).
        gamma: the dense reward's scale.
        **web_kwargs: more ``WebEnv`` arguments.
    """

    metadata = {"render_modes": []}

    def __init__(self, task: str, inet: str | Path | Instructor, element_cap: int = 100, dense_reward: bool = False,
                 gamma: float = 0.9, **web_kwargs: Any) -> None:
        from browser_env.env import WebEnv

        self.instructor = inet if isinstance(inet, Instructor) else load_inet(inet).instructor
        self.web = WebEnv(task, element_cap=element_cap, **web_kwargs)
        self.task = self.web.task
        self.knowledge = task_knowledge(self.task.name)
        self.dense_reward, self.gamma = dense_reward, gamma
        self.observation_space, self.action_space = self.web.observation_space, self.web.action_space
        self.goals: list[MetaGoal] = []
        self._potential = 0.0
        self.last_rrnd = None

    def _instructed(self, obs: dict) -> dict:
        """The observation with the generated instruction in place of the page's."""
        fields = tuple({"key": g.key, "value": g.value} for g in self.goals)
        return {**obs, "fields": fields, "utterance": "; ".join(f"{g.key}: {g.value}" for g in self.goals)}

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """RRND for a goal, INET for its instruction, then the page's initial state on the same seed."""
        if options:
            raise ValueError(f"the meta env takes no reset options ({', '.join(options)}): curricula need the oracle")
        super().reset(seed=seed)
        seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        obs, _ = self.web.reset(seed=seed)
        rrnd = run_rrnd(self.web, obs, np.random.default_rng([seed, 5]), self.knowledge)
        self.last_rrnd = rrnd
        goal = rrnd.goal
        keys = self.instructor.keys or list(self.knowledge)
        self.goals = [MetaGoal(f.key, f.value, locator(f.element, goal), f.attribute)
                      for f in self.instructor.generate(goal, keys)]
        obs, info = self.web.reset(seed=seed)
        set_typed_fields(self.web, [(g.key, g.value) for g in self.goals])
        obs = self._instructed(obs)
        sat = satisfied(obs["elements"], self.goals)
        self._potential = sum(sat) / max(1, len(sat))
        fields = [[g.key, g.value] for g in self.goals]
        goal_items = [{"selector": str(g.where), "check": g.attribute, "equals": g.value, "field": g.key,
                       "terminal": False} for g in self.goals]
        return obs, {"success": False, "potential": self._potential, "satisfied": sat, "invalid_action": None,
                     "elements_dropped": info.get("elements_dropped", 0), "steps": 0, "instruction": fields,
                     "utterance": obs["utterance"], "goal": goal_items, "seed": seed, "rrnd_steps": len(rrnd.acted)}

    def step(self, action: dict) -> tuple[dict, float, bool, bool, dict]:
        """One action on the page, judged against the generated goal."""
        obs, _, terminated, truncated, web_info = self.web.step(action)
        obs = self._instructed(obs)
        sat = satisfied(obs["elements"], self.goals)
        potential = sum(sat) / max(1, len(sat))
        done = terminated or truncated
        # The page's own end (its submit) with the generated goal held; the step limit is no such end.
        success = bool(terminated and all(sat) and "navigated" not in web_info and not web_info.get("step_limit"))
        reward = task_reward(done, success)
        if self.dense_reward:
            reward += potential_reward(self._potential, potential, self.gamma)
        self._potential = potential
        info = {"success": success, "potential": potential, "satisfied": sat,
                "invalid_action": web_info.get("invalid_action"), "elements_dropped": web_info.get("elements_dropped", 0),
                "steps": web_info.get("steps", 0), **({"step_limit": True} if web_info.get("step_limit") else {})}
        return obs, reward, terminated, truncated, info

    def close(self) -> None:
        """Close the page (safe twice)."""
        self.web.close()


def _register() -> None:
    for name in bundled_tasks():
        if env_id(meta_task(name)) not in registry:
            register(id=env_id(meta_task(name)), entry_point="trainers.meta.trainer:MetaTaskEnv", kwargs={"task": name},
                     disable_env_checker=True)


_register()


class MetaTrainer(Trainer):
    """Algorithm 3's second loop: QWeb on ``MetaTaskEnv`` with dense rewards, INET frozen.

    Args:
        task: the bundled task.
        inet: the trained INET checkpoint.
        model_config, dqn, reward, curriculum, total_steps, out_dir, resume, progress,
            env_kwargs: as for ``trainers.dqn.trainer.Trainer``; reward augmentation is forced on and
            a curriculum is refused (both need what MetaQWeb does without: the oracle), and so is
            ``num_envs`` > 1.
    """

    def __init__(self, task: str, inet: str | Path, model_config: Any, dqn: DQNConfig, reward: RewardConfig,
                 curriculum: CurriculumConfig, total_steps: int, out_dir: str | Path, resume: bool = False,
                 progress: bool = True, env_kwargs: dict[str, Any] | None = None,
                 init_from: str | Path | None = None, run_info: dict[str, Any] | None = None) -> None:
        if curriculum.kind != "none":
            raise ValueError("the meta-trainer uses no oracle, so no curriculum (--curriculum none)")
        if dqn.num_envs != 1:
            raise ValueError("the meta-trainer steps one env (RRND and INET run per episode on its page): "
                             f"--num-envs 1, not {dqn.num_envs}")
        if not reward.augment:
            logger.info("meta-trainer: reward augmentation on (the dense reward of Algorithm 3)")
            reward = dataclasses.replace(reward, augment=True)
        loaded = load_inet(inet)
        self.base_task = task
        self.inet_meta = {"task": task, "inet_trained_on": loaded.task,
                          "inet_steps": int(loaded.counters.get("global_step", 0)), "inet_keys": loaded.instructor.keys}
        self._original: gym.Env | None = None
        env_kwargs = dict(env_kwargs or {})
        self._page_kwargs = dict(env_kwargs)  # the original env's pages, observed as the run's are
        super().__init__(meta_task(task), model_config, dqn, reward, curriculum, total_steps, out_dir, resume=resume,
                         progress=progress, env_kwargs={**env_kwargs, "inet": loaded.instructor}, init_from=init_from,
                         run_info=run_info)

    def configs(self) -> dict[str, dict[str, Any]]:
        """The DQN trainer's configs plus the meta-training's."""
        return super().configs() | {"meta": dict(self.inet_meta)}

    def plot(self) -> None:
        """Redraw learning_curve.png (greedy points: the original environment)."""
        from trainers.run.plot import plot_learning_curve

        plot_learning_curve(self.out / "metrics.jsonl", self.out / "learning_curve.png",
                            f"MetaQWeb on {self.base_task} (eval: original env)")

    def evaluate(self, envs: Any) -> dict[str, Any]:
        """Greedy evaluation on held-out seeds, on INET's tasks and on the original environment."""
        import gymnasium

        env = envs.eval_env()

        if self._original is None:
            self._original = gymnasium.make(env_id(self.base_task), **self._page_kwargs)
        policy = GreedyPolicy(self.model, self.vocab, self.model_config, greedy=self.dqn.greedy,
                              avoid_noops=self.dqn.avoid_noops, avoid_loops=self.dqn.avoid_loops)
        n = self.dqn.eval_episodes
        with self.timers.time("eval"):
            meta = run_episodes(env, policy, n, EVAL_SEED_BASE)
            original = run_episodes(self._original, policy, n, EVAL_SEED_BASE)
        strip = lambda r: {k: v for k, v in r.items() if k != "per_episode"}  # noqa: E731
        self.last_eval = strip(original) | {"meta": strip(meta), "global_step": self.global_step}
        self.metrics.write(self.global_step, {
            "eval/success_rate": original["success_rate"], "eval/mean_reward": original["mean_reward"],
            "eval/mean_steps": original["mean_steps"], "eval/meta_success_rate": meta["success_rate"],
            "eval/meta_mean_reward": meta["mean_reward"], "time/wall_seconds": round(self.elapsed(), 3)})
        logger.info("step %d: greedy success %.3f on INET tasks, %.3f on the original env",
                    self.global_step, meta["success_rate"], original["success_rate"])
        return original

    def selection_score(self) -> tuple[float, float]:
        """best.pt is chosen on INET's tasks: the original environment's reward needs the page's oracle."""
        meta = self.last_eval["meta"]
        return float(meta["success_rate"]), float(meta["mean_reward"])

    def run(self):  # noqa: ANN201 - trainers.dqn.trainer.TrainResult
        """Train as the DQN trainer does; close the original-env page afterwards."""
        try:
            return super().run()
        finally:
            if self._original is not None:
                self._original.close()
                self._original = None
