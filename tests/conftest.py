"""Shared test helpers."""

from __future__ import annotations

from pathlib import Path

import pytest

from browser_env.tasks import TaskSpec, pages_root

PAGES = Path(__file__).parent / "browser_env" / "pages"


def fixture_task(page: str, max_steps: int = 5, max_fields: int = 1) -> TaskSpec:
    """A TaskSpec for a test page in tests/browser_env/pages (served beside the bundled core)."""
    return TaskSpec(
        name=page.removesuffix(".html"), page=page, root=PAGES, description="test page",
        instruction="test", success="test", max_steps=max_steps, max_fields=max_fields,
    )


@pytest.fixture
def make_fixture_env():
    """Build WebEnvs over test pages; they are closed afterwards."""
    from browser_env.env import WebEnv

    made = []

    def build(page: str, **kwargs):
        env = WebEnv(fixture_task(page), **kwargs)
        # Serve the bundled runtime under /miniwob/core and the test page under /miniwob.
        env._session.mounts["/miniwob/core"] = pages_root() / "core"
        env._session.mounts["/miniwob/tasks"] = pages_root() / "tasks"
        made.append(env)
        return env

    yield build
    for env in made:
        env.close()
