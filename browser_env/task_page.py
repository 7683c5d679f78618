"""A task's page in its sandboxed session: loading it, calling its driver, telling why a call failed.

``WebEnv`` has one; it keeps the gymnasium side (rewards, episode bookkeeping) and leaves
the browser side here.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any
from urllib.parse import urldefrag

from playwright.sync_api import Error as PlaywrightError

from browser_env.browser import ORIGIN
from browser_env.session import (
    BrowserCrashedError,
    PageScriptError,
    PageSession,
    PageTimeoutError,
    browser_alive,
    watchdog,
)

if TYPE_CHECKING:
    from browser_env.task_spec import TaskSpec

CONTEXT_GONE = (
    "Execution context was destroyed", "Cannot find default execution context", "Target page, context or browser has been closed",
    "Session closed", "navigat",
)
"""What a page call's error says when the document it ran in went away."""


def call_expression(method: str, args: list | tuple) -> str:
    """The page call ``__qweb.call('[method, args]')``: a JSON question, a JSON answer.

    Both are strings, so a page that replaced JSON, Array.prototype or the iterators touches
    neither (driver.js keeps its own built-ins, and session.evaluate runs no page script).
    """
    return "__qweb.call(" + json.dumps(json.dumps([method, list(args)], default=_plain)) + ")"


def _plain(value: Any) -> Any:
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    raise TypeError(f"page call argument {value!r} is not JSON data")


class TaskPage:
    """The page of one task, in a session of its own.

    Attributes:
        name: the task's name, for messages.
        session: the sandboxed context and page.
        url: the task page's address.
        call_timeout: seconds a page call may take before the watchdog restarts the browser.
        loaded: whether the task page is loaded and its driver answers.
        left: the page left by itself: the next load starts on a fresh one.
    """

    def __init__(self, task: TaskSpec, call_timeout: float) -> None:
        """Set the page up; nothing is launched until it is first opened."""
        self.name = task.name
        self.session = PageSession({task.mount: task.root}, init_scripts=task.init_scripts)
        self.url = f"{ORIGIN}{task.mount}/{task.page}"
        self.call_timeout = float(call_timeout)
        self.loaded = False
        self.left = False

    def call(self, method: str, *args: Any) -> Any:
        """Call ``__qweb.<method>(*args)`` in the page; one round trip.

        The page answers with a JSON string: Playwright validates structured results
        field by field, which costs more than the whole step on big trees.
        """
        page = self.session.open()
        dog = watchdog()
        dog.arm(self.call_timeout)
        try:
            raw = self.session.evaluate(call_expression(method, args))
        except PlaywrightError as exc:
            dog.disarm()
            raise self.failure(exc, page) from exc
        finally:
            dog.disarm()
        return self.decode(raw)

    def decode(self, raw: str) -> Any:
        """The driver's JSON answer as data, or the page's error since the call."""
        errs = self.session.take_errors()
        if errs:
            raise PageScriptError(f"{self.name}: page script error: {errs[0]}")
        if type(raw) is not str:
            raise PageScriptError(f"{self.name}: the page's answer is not the driver's (got {type(raw).__name__}); "
                                  "did a page script replace window.__qweb?")
        try:
            return json.loads(raw)
        except ValueError as exc:
            raise PageScriptError(f"{self.name}: the page's answer is not JSON ({exc})") from exc

    def failure(self, exc: Exception, page: Any) -> Exception:
        """Turn a failed page call into the error that says what happened."""
        errs = self.session.take_errors()
        msg = str(exc).splitlines()[0]
        if watchdog().fired:
            self.loaded = False
            return PageTimeoutError(
                f"{self.name}: the page did not answer within {self.call_timeout:g}s (an endless script?); "
                "the browser was restarted and the next reset recovers"
            )
        if not browser_alive() or self.session.crashed or page.is_closed() or "Target crashed" in msg:
            self.loaded = False
            return BrowserCrashedError(f"{self.name}: the browser died ({msg})")
        if errs:
            return PageScriptError(f"{self.name}: page script error: {errs[0]}")
        return PageScriptError(f"{self.name}: {msg}")

    def load(self, fresh_page: bool = False) -> None:
        """Load the task page; on a fresh page when the old one left by itself."""
        self.loaded = False
        self.session.open()
        self.session.take_errors()
        fresh_page, self.left = fresh_page or self.left, False
        dog = watchdog()
        dog.arm(2 * self.call_timeout + 1)  # a load the old page interrupts is tried once more
        try:
            self.session.load(self.url, self.call_timeout, fresh_page=fresh_page)
        except PlaywrightError as exc:
            dog.disarm()
            err = self.failure(exc, self.session.page or self.session.open())
            raise type(err)(f"{self.name}: could not load {self.url}: {err}") from exc
        finally:
            dog.disarm()
        errs = self.session.take_errors()
        if errs:
            raise PageScriptError(f"{self.name}: page script error while loading: {errs[0]}")
        self.loaded = True

    def on_task_page(self) -> bool:
        """Whether the live page still shows the task page."""
        page = self.session.page
        return page is not None and not page.is_closed() and urldefrag(page.url)[0] == self.url

    def prepare(self, reload: bool) -> bool:
        """Load the task page when the episode needs it fresh (``reload``: always); whether it did."""
        left = self.loaded and not self.on_task_page()  # since the last episode ended
        if reload or not self.loaded or left:
            self.load(fresh_page=left)
            return True
        return False

    def check_loaded(self, out: dict, fresh: bool) -> None:
        """Raise the error of a page that navigated by itself while loading (see ``WebEnv.check_reset``)."""
        sandbox = self.session.sandbox
        moved = out.get("navigated_at_load") or (sandbox.navigations[0] if fresh and sandbox.navigations else None)
        sandbox.navigations.clear()
        if moved:
            self.loaded = False
            raise PageScriptError(
                f"{self.name}: the page navigated by itself while loading ({moved}); "
                f"a task page must stay on {self.url}"
            )

    def navigation(self, out: dict | None, exc: Exception | None) -> str | None:
        """How the page left during a step call, or None when it stayed.

        Args:
            out: the driver's answer, or None when the call failed.
            exc: the call's error (neither a crash nor a timeout), or None.

        Raises:
            Exception: ``exc`` itself, when it is not the error of a page that went away.
        """
        if exc is not None:
            if not any(s in str(exc) for s in CONTEXT_GONE) and self.on_task_page():
                raise exc
            self.left = True
            return "page navigated away"
        navigated = out.get("navigated")
        if navigated is None and self.session.sandbox.navigations:
            navigated = "navigation to " + self.session.sandbox.navigations.pop()
        if navigated is None and not self.on_task_page():
            self.left = True
            navigated = self.session.page.url if self.session.page else "page closed"
        return navigated

    def forget(self) -> None:
        """The page left the task: the next reset loads it again, and its held navigations go."""
        self.loaded = False
        if self.session.sandbox is not None:
            self.session.sandbox.navigations.clear()
