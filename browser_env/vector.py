"""Several task pages stepped together: one browser, one page each, one batched round trip.

``WebVectorEnv`` is a ``gymnasium.vector.VectorEnv``. Each step sends every page its
action at once and waits for all answers together, so the pages' renderers work in
parallel while Python waits once. Sub-environments reset automatically on the step
after their episode ends (gymnasium's ``AutoresetMode.NEXT_STEP``); the action given to a
resetting sub-environment that step is ignored. A caller that picks each episode's seed and
options itself (the DQN trainer) resets the ended ones explicitly instead, with gymnasium's
``options={"reset_mask": mask}`` (as ``SyncVectorEnv`` takes it): only the masked
sub-environments reset, with their entry of the seed list and the other options, and
nothing autoresets on the next step.
"""

from __future__ import annotations

import asyncio
import logging
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector.utils import batch_space
from playwright.sync_api import Error as PlaywrightError

from browser_env.env import WebEnv
from browser_env.session import BrowserCrashedError, PageScriptError, evaluate_answer, evaluate_params, watchdog
from browser_env.task_page import call_expression

logger = logging.getLogger(__name__)


class WebVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` copies of a task in one browser.

    Observations are batched as gymnasium batches non-numeric spaces: a dict whose values
    are tuples with one entry per sub-environment (``unbatch`` gives per-env dicts).
    Actions: a dict of integer arrays (``element``, ``kind``, ``field``), shape ``(num_envs,)``,
    or a sequence of per-env action dicts.
    """

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, task: str, num_envs: int, **env_kwargs: Any) -> None:
        """Create the sub-environments; the browser starts on the first reset."""
        if num_envs < 1:
            raise ValueError("num_envs must be at least 1")
        self.envs = [WebEnv(task, **env_kwargs) for _ in range(num_envs)]
        self.num_envs = num_envs
        self.single_observation_space = self.envs[0].observation_space
        self.single_action_space = self.envs[0].action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._needs_reset = np.ones(num_envs, dtype=bool)
        self._last_obs: list[dict | None] = [None] * num_envs

    # ------------------------------------------------------------- batching --
    def _call_all(self, envs: list[WebEnv], calls: list[tuple[str, list]]) -> list[tuple[Any, Exception | None]]:
        """Run one page call per env concurrently; ``(answer, None)`` or ``(None, error)`` each."""
        pages = [e._session.open() for e in envs]
        coros = [e._session.cdp._impl_obj.send("Runtime.evaluate", evaluate_params(call_expression(m, a)), None)
                 for e, (m, a) in zip(envs, calls, strict=True)]
        dog = watchdog()
        dog.arm(max(e.call_timeout for e in envs))
        try:
            # Playwright's sync pages run their coroutines on a shared loop; gather them there.
            raws = pages[0]._sync(asyncio.gather(*coros, return_exceptions=True))
        finally:
            dog.disarm()
        results = []
        for env, page, res in zip(envs, pages, raws, strict=True):
            if isinstance(res, BaseException) and not isinstance(res, PlaywrightError):
                raise res
            try:
                raw = res if isinstance(res, PlaywrightError) else evaluate_answer(res)
            except PlaywrightError as exc:
                raw = exc
            if isinstance(raw, PlaywrightError):
                results.append((None, env._task_page.failure(raw, page)))
                continue
            try:
                results.append((env._task_page.decode(raw), None))
            except PageScriptError as exc:
                results.append((None, exc))
        return results

    def _reset_some(self, which: list[int], seeds: list[int | None], options: dict | None) -> dict[int, tuple]:
        plans = {i: self.envs[i]._plan_reset(seeds[k], options) for k, i in enumerate(which)}
        fresh = {i: self.envs[i].prepare_page() for i in which}
        calls = [("reset", [plans[i][0], plans[i][1], self.envs[i]._opts]) for i in which]
        done = {}
        for i, (out, exc) in zip(which, self._call_all([self.envs[i] for i in which], calls), strict=True):
            env = self.envs[i]
            if isinstance(exc, BrowserCrashedError) or (exc is not None and not fresh[i] and env.left_page(exc)):
                done[i] = env.reset(seed=plans[i][0], options=options)  # relaunch or reload, then retry once
                continue
            if exc is not None:
                raise exc
            done[i] = env._finish_reset(env.check_reset(out, fresh[i]), plans[i][0], plans[i][2])
        return done

    # ------------------------------------------------------------------ gym --
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Reset every sub-environment, or those of ``options["reset_mask"]``.

        Args:
            seed: None, an int (sub-env i gets ``seed + i``) or one seed per sub-env.
            options: reset options of every reset sub-env; ``reset_mask`` (a bool array of shape
                ``(num_envs,)``) resets only the sub-envs it marks; the others keep their state
                and their last observation.

        Returns:
            The batched observations of all sub-envs, and the infos of the reset ones.
        """
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"expected {self.num_envs} seeds, got {len(seeds)}")
        options = dict(options or {})
        mask = np.asarray(options.pop("reset_mask", np.ones(self.num_envs, dtype=bool)))
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
            raise ValueError(f"reset_mask must be a bool array of shape ({self.num_envs},) with a True entry")
        which = [int(i) for i in np.flatnonzero(mask)]
        if any(self._last_obs[i] is None for i in range(self.num_envs) if not mask[i]):
            raise ValueError("reset_mask: every sub-environment needs a first reset")
        results = self._reset_some(which, [seeds[i] for i in which], options or None)
        infos: dict = {}
        for i in which:
            self._last_obs[i] = results[i][0]
            self._needs_reset[i] = False
            infos = self._add_info(infos, results[i][1], i)
        return self._batch(list(self._last_obs)), infos

    def step(self, actions: Any) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step every sub-environment; those whose episode ended last step reset instead."""
        per_env = self._split(actions)
        resetting = [i for i in range(self.num_envs) if self._needs_reset[i]]
        stepping = [i for i in range(self.num_envs) if not self._needs_reset[i]]
        results: dict[int, tuple] = {}
        if resetting:
            for i, (obs, info) in self._reset_some(resetting, [None] * len(resetting), None).items():
                results[i] = (obs, 0.0, False, False, info)
        if stepping:
            plans = [self.envs[i]._plan_step(per_env[i]) for i in stepping]
            answers = self._call_all([self.envs[i] for i in stepping], [(m, a) for m, a, _ in plans])
            for i, (_, _, invalid), (out, exc) in zip(stepping, plans, answers, strict=True):
                results[i] = self.envs[i]._finish_step(out, invalid, exc)
        obs, rewards = [], np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        infos: dict = {}
        for i in range(self.num_envs):
            o, r, te, tr, info = results[i]
            obs.append(o)
            self._last_obs[i] = o
            rewards[i], terminated[i], truncated[i] = r, te, tr
            infos = self._add_info(infos, info, i)
        self._needs_reset = terminated | truncated
        return self._batch(obs), rewards, terminated, truncated, infos

    def _split(self, actions: Any) -> list[dict]:
        if isinstance(actions, dict):
            return [{k: int(np.asarray(v)[i]) for k, v in actions.items()} for i in range(self.num_envs)]
        actions = list(actions)
        if len(actions) != self.num_envs:
            raise ValueError(f"expected {self.num_envs} actions, got {len(actions)}")
        return actions

    @staticmethod
    def _batch(obs: list[dict]) -> dict:
        return {k: tuple(o[k] for o in obs) for k in obs[0]}

    @staticmethod
    def unbatch(obs: dict) -> list[dict]:
        """Per-env observation dicts from a batched observation."""
        n = len(next(iter(obs.values())))
        return [{k: v[i] for k, v in obs.items()} for i in range(n)]

    def resetting(self) -> np.ndarray:
        """Which sub-environments will reset (and ignore their action) on the next step."""
        return self._needs_reset.copy()

    def oracle_actions(self) -> list[dict | None]:
        """Each sub-environment's oracle action (None where it has none or is resetting)."""
        return [None if self._needs_reset[i] else e.oracle_action() for i, e in enumerate(self.envs)]

    def close_extras(self, **kwargs: Any) -> None:
        """Close every sub-environment (and the browser when nothing else uses it)."""
        for env in self.envs:
            env.close()
