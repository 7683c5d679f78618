"""qweb browser environment: MiniWoB-style task pages in headless Chromium.

Importing this package registers ``qweb/<task>-v0`` for every bundled task with a
string entry point; nothing is launched until an environment is reset.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from browser_env.actions import ActionKind, WebAction
from browser_env.tasks import TaskSpec, UnknownTaskError, bundled_tasks, get_task

__all__ = ["ActionKind", "WebAction", "TaskSpec", "UnknownTaskError", "bundled_tasks", "get_task", "make_env", "env_id"]


def env_id(task: str) -> str:
    """The gymnasium id of a task."""
    return f"qweb/{task}-v0"


def _register_all() -> None:
    for name in bundled_tasks():
        if env_id(name) not in registry:
            register(
                id=env_id(name),
                entry_point="browser_env.env:WebEnv",
                kwargs={"task": name},
                max_episode_steps=None,
                disable_env_checker=False,
            )


def make_env(task: str, **kwargs):  # noqa: ANN201 - returns a gymnasium.Env
    """Create the environment of a task, with a clear error for unknown ids.

    Args:
        task: the task id, e.g. ``click-button``.
        **kwargs: passed to ``WebEnv`` (element_cap, dense_reward, gamma, render_mode, ...).
    """
    import gymnasium

    get_task(task)  # raises UnknownTaskError listing the known tasks
    return gymnasium.make(env_id(task), **kwargs)


_register_all()
