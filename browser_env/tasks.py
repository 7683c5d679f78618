"""The registry of bundled task pages and their metadata (read without a browser)."""

from __future__ import annotations

import json
from pathlib import Path

from browser_env.task_spec import CLOCK_JS, TaskSpec, UnknownTaskError, pages_root

__all__ = ["CLOCK_JS", "TaskSpec", "UnknownTaskError", "all_tasks", "bundled_tasks", "get_task", "load_spec", "pages_root"]

REQUIRED_KEYS = ("name", "description", "instruction", "success", "max_steps", "max_fields")


def load_spec(meta_path: Path, root: Path) -> TaskSpec:
    """Read one task's ``<name>.json``, with a clear error when it is malformed."""
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"task metadata {meta_path} is not valid JSON: {exc}") from exc
    missing = [k for k in REQUIRED_KEYS if k not in meta]
    if missing:
        raise ValueError(f"task metadata {meta_path} lacks {', '.join(missing)}")
    page = meta_path.with_suffix(".html")
    if not page.is_file():
        raise ValueError(f"task {meta['name']} has no page {page}")
    return TaskSpec(
        name=meta["name"],
        page=str(page.relative_to(root)),
        root=root,
        description=meta["description"],
        instruction=meta["instruction"],
        success=meta["success"],
        max_steps=int(meta["max_steps"]),
        max_fields=int(meta["max_fields"]),
        instruction_space=meta.get("instruction_space"),
        trivial=bool(meta.get("trivial", False)),
        label_names=bool(meta.get("label_names", False)),
    )


def bundled_tasks() -> dict[str, TaskSpec]:
    """Every bundled task, by name, in name order."""
    root = pages_root()
    specs = [load_spec(p, root) for p in sorted((root / "tasks").glob("*.json"))]
    return {s.name: s for s in specs}


def get_task(name: str) -> TaskSpec:
    """Look a task up by id.

    Raises:
        UnknownTaskError: naming the known tasks.
    """
    if name.startswith("miniwob:"):
        from browser_env import official  # optional source: the `miniwob` package

        return official.official_task(name)
    tasks = bundled_tasks()
    if name not in tasks:
        known = ", ".join(tasks)
        raise UnknownTaskError(f"unknown task {name!r}; known tasks: {known} (and miniwob:<name> with the miniwob extra)")
    return tasks[name]


def all_tasks() -> dict[str, TaskSpec]:
    """Bundled tasks plus the official MiniWoB++ ones when the ``miniwob`` package is installed."""
    tasks = dict(bundled_tasks())
    try:
        from browser_env import official

        tasks.update(official.official_tasks())
    except ImportError:
        pass
    return tasks
