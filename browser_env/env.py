"""The gymnasium environment: a task page in headless Chromium."""

from __future__ import annotations

import copy
import io
import logging
import threading
from typing import Any

import gymnasium as gym
import numpy as np

from browser_env.actions import ActionKind, WebAction, action_dict, action_row
from browser_env.elements import LABEL_NAMES
from browser_env.rewards import FAILURE_REWARD, potential_reward, task_reward
from browser_env.session import BrowserCrashedError, PageScriptError, PageTimeoutError
from browser_env.spaces import action_space, elements_from_rows, observation_space
from browser_env.step_info import StepInfo
from browser_env.task_page import CONTEXT_GONE, TaskPage, call_expression
from browser_env.tasks import TaskSpec, get_task

__all__ = ["GoalOutsideTreeError", "StepInfo", "WebEnv", "call_expression"]

logger = logging.getLogger(__name__)


class GoalOutsideTreeError(RuntimeError):
    """The oracle's next target is an element the capped observation does not show."""


def label_names_mode(task: TaskSpec, label_names: str | None) -> str:
    """The ``label_names`` an environment of ``task`` reads with: the given one, else the task's.

    Raises:
        ValueError: a value outside ``LABEL_NAMES``.
    """
    if label_names is None:
        return "labels" if task.label_names else "off"
    if label_names not in LABEL_NAMES:
        raise ValueError(f"label_names must be one of {', '.join(LABEL_NAMES)}, not {label_names!r}")
    return label_names


class WebEnv(gym.Env):
    """A MiniWoB-style web task driven through a real headless Chromium.

    ## Description
    The page shows an instruction (a natural-language sentence and its ordered key/value
    fields) and a small web form or widget. The agent must change the page so that it
    matches the instruction's goal state (paper section 3).

    ## Action Space
    ``Dict(element=Discrete(element_cap), kind=Discrete(2), field=Discrete(max_fields))``:
    click (kind 0) or type (kind 1) the value of instruction field ``field`` into the
    element at index ``element`` of the current observation. A ``WebAction`` (by ref) is
    also accepted. Actions on missing elements are invalid steps (penalty, no change).

    ## Observation Space
    ``Dict(utterance, fields, elements)``: see ``docs/observation.md``. ``elements`` is the
    visible DOM tree under the task area in document order, capped at ``element_cap``.

    ## Rewards
    -0.1 per step; +1 on a step that ends the episode in success, -1 on one that ends in
    failure (including the step limit). With ``dense_reward`` the potential-based term
    ``gamma * (potential' - potential)`` of section 4.2 is added to every step.

    ## Starting State
    ``reset(seed=S)`` starts the page's episode S without reloading the page: same seed and
    same actions give the same observations and rewards. Options: ``warm_start_p``
    (curriculum warm-start, Algorithm 1), ``goal_subset`` (goal simulation: goal item indices
    that make the sub-goal, reached as soon as they hold), ``goal_subset_end`` (the sub-goal
    also takes the page's own end: the episode ends as the page ends it, its submit, and
    succeeds when the subset's items hold) and ``goal_subset_instruction`` (the observation
    shows only the sub-goal's instruction fields: those its items name, in page order).

    ## Episode End
    Terminated when the task ends (an answer or submit click) or the page navigates away (any
    way: a link, ``location=``, ``form.submit()``, a meta refresh, history; the sandbox keeps
    the document, ``info["navigated"]`` says how) or ``max_steps`` is reached: the step limit
    is part of every task, so reaching it is ``terminated=True`` with the failure reward and
    ``info["step_limit"]``, nothing to bootstrap. Truncated (cut short from outside, so a
    learner may bootstrap or drop the step) only when the browser dies
    (``info["browser_crashed"]``; the next reset relaunches it) or the watchdog stops a page.

    An environment belongs to the thread that made it; ``close()`` frees its page (and the
    browser, with the last environment) in any order of calls, and a reset after it opens
    the page again.

    ## Arguments
    ``gymnasium.make("qweb/click-button-v0", element_cap=100, dense_reward=False)``.
    ``label_names``: how a form control's ``aria_label`` is read (``LABEL_NAMES``): ``"off"``
    (its ``aria-label`` or ``title``), ``"labels"`` (its accessible name: ``aria-labelledby``,
    ``aria-label``, its ``<label>``s, ``title``) or ``"nearby"`` (that, and a box with none takes
    the words beside it: the text of the smallest element around it that holds no other
    control); None takes the task's (``"labels"`` where ``TaskSpec.label_names``, else ``"off"``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        task: str | TaskSpec,
        element_cap: int = 100,
        dense_reward: bool = False,
        gamma: float = 0.99,
        step_ms: int = 100,
        max_steps: int | None = None,
        render_mode: str | None = None,
        call_timeout: float = 20.0,
        label_names: str | None = None,
    ) -> None:
        """Create the environment; the browser starts on the first reset."""
        self.task = get_task(task) if isinstance(task, str) else task
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        self.render_mode = render_mode
        self.element_cap = int(element_cap)
        self.dense_reward = dense_reward
        self.gamma = gamma
        self.max_steps = int(max_steps or self.task.max_steps)
        self.label_names = label_names_mode(self.task, label_names)
        self._opts = {"cap": self.element_cap, "step_ms": step_ms, "settle_ms": int(self.task.settle_ms),
                      "label_names": self.label_names != "off",
                      "nearby_labels": self.label_names == "nearby"}
        self.observation_space = observation_space(self.element_cap)
        self.action_space = action_space(self.element_cap, self.task.max_fields)
        self._task_page = TaskPage(self.task, call_timeout)
        self._session = self._task_page.session
        self._obs: dict[str, Any] | None = None
        self._fields: list[list[str]] = []
        self._page_field: list[int] = []
        self._narrow = False
        self._potential = 0.0
        self._steps = 0
        self._done = True
        self._warned_cap = False

    # ------------------------------------------------------------------ page --
    @property
    def page(self):  # noqa: ANN201 - playwright Page
        """The live Playwright page (for screenshots and debugging)."""
        return self._session.open()

    @property
    def call_timeout(self) -> float:
        """Seconds a page call may take before the watchdog restarts the browser."""
        return self._task_page.call_timeout

    def _call(self, method: str, *args: Any) -> Any:
        """Call ``__qweb.<method>(*args)`` in the page; one round trip (``TaskPage.call``)."""
        return self._task_page.call(method, *args)

    # ------------------------------------------------------------------- gym --
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Start an episode; see the class docstring for the options."""
        page_seed, page_options, warm_p = self._plan_reset(seed, options)
        try:
            out = self._start(page_seed, page_options)
        except BrowserCrashedError:
            logger.warning("%s: browser died; relaunching", self.task.name)
            out = self._start(page_seed, page_options)
        return self._finish_reset(out, page_seed, warm_p)

    def _plan_reset(self, seed: int | None, options: dict | None) -> tuple[int, dict, float]:
        if threading.get_ident() != self._session.thread:
            self._session.check_thread()
        super().reset(seed=seed)
        options = dict(options or {})
        page_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        warm_p = float(options.pop("warm_start_p", 0.0))
        page_options = {}
        self._narrow = bool(options.pop("goal_subset_instruction", False))
        if options.get("goal_subset") is not None:
            page_options["goal_subset"] = [int(i) for i in options.pop("goal_subset")]
            page_options["goal_subset_end"] = bool(options.pop("goal_subset_end", False))
        if options:
            raise ValueError(f"unknown reset options: {', '.join(options)}")
        return page_seed, page_options, warm_p

    def _finish_reset(self, out: dict, page_seed: int, warm_p: float) -> tuple[dict, dict]:
        instruction = out["instruction"]
        if self.task.fields_from_utterance is not None:
            instruction["fields"] = [list(kv) for kv in self.task.fields_from_utterance(instruction["utterance"])]
        self._fields = instruction["fields"]
        self._page_field = list(range(len(self._fields)))  # shown field -> the page's field index
        if self._narrow and instruction.get("goal_subset") is not None:
            self._narrow_fields(instruction)
        if warm_p > 0:
            out = self._warm_start(instruction, page_seed, warm_p)
        self._steps = 0
        self._done = False
        self._potential = float(out["status"]["potential"])
        self._obs = self._observation(out, instruction)
        info = StepInfo.from_answer(out, self._steps, None, instruction=instruction["fields"],
                                    utterance=instruction["utterance"], goal=instruction["goal"], seed=page_seed)
        return self._obs, info.as_dict()

    def _narrow_fields(self, instruction: dict) -> None:
        # Goal simulation with the sub-instruction: the fields the sub-goal's items name. A
        # sub-goal naming none (only the submit, or items without a field) keeps them all.
        keys = {instruction["goal"][i].get("field") for i in instruction["goal_subset"]} - {None}
        shown = [i for i, (key, _) in enumerate(self._fields) if key in keys]
        if shown:
            self._page_field = shown
            self._fields = [self._fields[i] for i in shown]

    def _start(self, page_seed: int, page_options: dict) -> dict:
        args = (page_seed, page_options, self._opts)
        if self.prepare_page():
            return self.check_reset(self._call("reset", *args), fresh=True)
        try:
            return self.check_reset(self._call("reset", *args), fresh=False)
        except PageScriptError as exc:
            if not self.left_page(exc):
                raise
            self._task_page.load(fresh_page=True)
            return self.check_reset(self._call("reset", *args), fresh=True)

    def left_page(self, exc: Exception) -> bool:
        """Whether a failed reset call failed because the page had left since the last episode.

        (A document that no request made, such as about:blank, gets past the sandbox.)
        """
        return not isinstance(exc, PageTimeoutError) and any(s in str(exc) for s in CONTEXT_GONE)

    def prepare_page(self) -> bool:
        """Load the task page when the episode needs it fresh; whether it did."""
        return self._task_page.prepare(self.task.reload_on_reset)

    def check_reset(self, out: dict, fresh: bool) -> dict:
        """The driver's reset answer, or the error of a page that navigated by itself while loading.

        Args:
            out: what the driver's reset returned.
            fresh: whether the page was loaded for this reset (then navigations the sandbox
                held back since are the new document's own).
        """
        self._task_page.check_loaded(out, fresh)
        if out["dom"]["dropped"] and not self._warned_cap:
            self._warned_cap = True
            logger.warning("%s: %d elements beyond element_cap=%d are not observed; raise element_cap to show them",
                           self.task.name, out["dom"]["dropped"], self.element_cap)
        return out

    def _warm_start(self, instruction: dict, page_seed: int, p: float) -> dict:
        # Algorithm 1: each (non-terminal) goal item is pre-solved by the oracle with prob. p.
        rng = np.random.default_rng([page_seed, 7919])
        items = [i for i, g in enumerate(instruction["goal"]) if not g["terminal"] and rng.random() < p]
        return self._call("runOracle", items, 50, self._opts)

    def step(self, action: dict | WebAction) -> tuple[dict, float, bool, bool, dict]:
        """Take one composite action."""
        method, args, invalid = self._plan_step(action)
        try:
            out, exc = self._call(method, *args), None
        except (BrowserCrashedError, PageScriptError) as err:
            out, exc = None, err
        return self._finish_step(out, invalid, exc)

    def _plan_step(self, action: dict | WebAction) -> tuple[str, list, str | None]:
        """The page call a step needs: ``(method, args, invalid reason or None)``."""
        if threading.get_ident() != self._session.thread:
            self._session.check_thread()
        if self._done or self._obs is None:
            raise RuntimeError("step() called before reset() or after the episode ended; call reset()")
        self._steps += 1
        web, invalid = self._resolve(action)
        if web is None:
            return "observe", [self._opts], invalid
        text = self._fields[web.field][1] if web.kind == ActionKind.TYPE else ""
        act = {"kind": "click" if web.kind == ActionKind.CLICK else "type", "ref": web.ref, "text": text}
        return "step", [act, self._opts], None

    def _finish_step(self, out: dict | None, invalid: str | None, exc: Exception | None) -> tuple:
        """Rewards, episode end and observation from the page's answer (or its failure)."""
        if isinstance(exc, BrowserCrashedError):
            return self._end_crashed(exc)
        if isinstance(exc, PageTimeoutError):
            self._done = True
            raise exc
        if out is not None:
            invalid = out.get("invalid") or invalid
        navigated = self._task_page.navigation(out, exc)
        # A task that ended itself this step keeps its verdict (a submit whose handler also
        # calls form.submit()); the navigation, held back by the sandbox, changes nothing.
        if navigated is not None and (out is None or not out["status"]["done"]):
            return self._end_navigated(navigated)
        status = out["status"]
        done = bool(status["done"])
        # The step limit is part of every task here (the paper's), so reaching it ends the MDP
        # as a failure: terminated, with nothing to bootstrap (Gymnasium's terminated/truncated).
        step_limit = not done and self._steps >= self.max_steps
        reward = task_reward(done or step_limit, bool(status["success"]) and done)
        potential = float(status["potential"])
        if self.dense_reward:
            reward += potential_reward(self._potential, potential, self.gamma)
        self._potential = potential
        self._done = done or step_limit
        self._obs = self._observation(out)
        info = StepInfo.from_answer(out, self._steps, invalid, step_limit=step_limit)
        return self._obs, reward, done or step_limit, False, info.as_dict()

    def _end_crashed(self, exc: Exception) -> tuple[dict, float, bool, bool, dict]:
        # A dead browser is nobody's fault in the episode: truncate it; reset relaunches.
        logger.warning("%s: %s; episode truncated", self.task.name, exc)
        self._done = True
        info = StepInfo.without_answer(self._potential, self._steps, browser_crashed=str(exc))
        return copy.deepcopy(self._obs), task_reward(False, False), False, True, info.as_dict()

    def _end_navigated(self, where: str) -> tuple[dict, float, bool, bool, dict]:
        # Leaving the task page ends the episode as a failure; next reset reloads.
        logger.info("%s: page navigated away (%s); episode fails", self.task.name, where)
        self._task_page.forget()
        self._done = True
        info = StepInfo.without_answer(self._potential, self._steps, navigated=where)
        return copy.deepcopy(self._obs), FAILURE_REWARD, True, False, info.as_dict()

    def _resolve(self, action: dict | WebAction) -> tuple[WebAction | None, str | None]:
        """Map an action to a ref-addressed WebAction, or say why it is invalid."""
        if isinstance(action, WebAction):
            web = action
        else:
            try:
                index, kind, field = action_row(action)
            except (AttributeError, KeyError, TypeError, ValueError) as exc:
                raise ValueError(f"action must be a dict with element, kind, field (got {action!r})") from exc
            elements = self._obs["elements"]
            if not 0 <= index < len(elements):
                return None, f"element index {index} is outside the tree of {len(elements)} elements"
            if kind not in (0, 1):
                return None, f"kind must be 0 (click) or 1 (type), not {kind}"
            web = WebAction(ActionKind(kind), elements[index]["ref"], field)
        if web.kind == ActionKind.TYPE and not 0 <= web.field < len(self._fields):
            return None, f"field {web.field} is outside the instruction's {len(self._fields)} fields"
        return web, None

    def _observation(self, out: dict, instruction: dict | None = None) -> dict:
        if instruction is not None:
            self._utterance = instruction["utterance"]
        return {
            "utterance": self._utterance,
            # Fresh containers every step: users keep observations around.
            "fields": tuple({"key": k, "value": v} for k, v in self._fields),
            "elements": elements_from_rows(out["dom"]["rows"], out["dom"]["acted"]),
        }

    # ---------------------------------------------------------------- extras --
    def oracle_action(self, goal_items: list[int] | None = None) -> dict | None:
        """The oracle's next action as an env action dict, or None when it has nothing to do."""
        if self._done or self._obs is None:
            return None
        a = self._call("oracleAction", goal_items, True)
        if a is None:
            return None
        refs = [e["ref"] for e in self._obs["elements"]]
        if a["ref"] not in refs:
            raise GoalOutsideTreeError(
                f"{self.task.name}: the oracle's next target ({a.get('target') or 'ref ' + str(a['ref'])}) is outside "
                f"the observed tree, which keeps the first element_cap={self.element_cap} elements; raise element_cap "
                "(WebEnv(element_cap=N), qweb eval --element-cap N)"
            )
        page_field = max(0, a["field"])
        field = self._page_field.index(page_field) if page_field in self._page_field else 0
        return action_dict((refs.index(a["ref"]), ActionKind.CLICK if a["kind"] == "click" else ActionKind.TYPE, field))

    def set_instruction_fields(self, fields: list[tuple[str, str]] | list[list[str]]) -> None:
        """Replace the instruction the agent sees and types from, for the rest of the episode.

        For instructions that do not come from the page (MetaQWeb's generated instructions,
        RRND's knowledge-source values): type actions then type these values and the next
        observations show them. The page's own goal and reward are unchanged.
        """
        if self._done or self._obs is None:
            raise RuntimeError("set_instruction_fields() needs a running episode; call reset() first")
        self._fields = [[str(k), str(v)] for k, v in fields]
        self._page_field = list(range(len(self._fields)))

    def snapshot_html(self) -> str:
        """The current page as HTML with live state in ``data-qweb-*`` attributes."""
        return self._call("snapshot", self._opts)

    def render(self) -> np.ndarray | None:
        """An RGB screenshot of the page when ``render_mode='rgb_array'``."""
        if self.render_mode != "rgb_array":
            return None
        from PIL import Image

        png = self._session.open().screenshot()
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))

    def close(self) -> None:
        """Release the page (and the browser when no other env uses it).

        Safe twice and in any order: a reset after close opens the page again, and the next
        close releases it (the session counts its users, never twice).
        """
        self._session.close()
