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
    """The gymnasium id of a task: ``qweb/<task>-v0``, ``qweb/miniwob.<name>-v0`` for ``miniwob:<name>``.

    ``gymnasium.make`` reads a ``:`` in an id as ``module:id``, so the source prefix takes a dot.
    """
    return f"qweb/{task.replace(':', '.', 1)}-v0"


def _register_all() -> None:
    for name in bundled_tasks():
        if env_id(name) not in registry:
            register(
                id=env_id(name),
                entry_point="browser_env.env:WebEnv",
                vector_entry_point="browser_env.vector:WebVectorEnv",
                kwargs={"task": name},
                max_episode_steps=None,
                disable_env_checker=False,
            )


def _register_official() -> None:
    # Optional source: ids qweb/miniwob.<name>-v0 when the `miniwob` package is importable
    # (importing it costs a few ms and registers only its own gymnasium ids).
    try:
        from browser_env.official import PREFIX, official_names

        names = official_names()
    except ImportError:
        return
    for name in names:
        if env_id(PREFIX + name) not in registry:
            register(
                id=env_id(PREFIX + name),
                entry_point="browser_env.env:WebEnv",
                vector_entry_point="browser_env.vector:WebVectorEnv",
                kwargs={"task": PREFIX + name},
            )


def make_env(task: str, **kwargs):  # noqa: ANN201 - returns a gymnasium.Env
    """Create the environment of a task, with a clear error for unknown ids.

    Args:
        task: the task id, e.g. ``click-button`` or ``miniwob:click-button``.
        **kwargs: passed to ``WebEnv`` (element_cap, dense_reward, gamma, render_mode, ...).
    """
    import gymnasium

    get_task(task)  # raises UnknownTaskError listing the known tasks
    return gymnasium.make(env_id(task), **kwargs)


_register_all()
_register_official()
