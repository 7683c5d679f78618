"""One shared headless Chromium per process; one context and page per environment.

Launching Chromium costs about half a second, so environments in one process
share a browser (each in its own context, which isolates storage and routes).
A crashed browser is noticed and relaunched on the next page request.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from playwright.sync_api import Browser, BrowserContext, Page, Playwright, sync_playwright

from browser_env.browser import Sandbox, browser_pids, launch_browser, new_context

logger = logging.getLogger(__name__)


class PageScriptError(RuntimeError):
    """A script on the task page threw; the message is the page's own."""


class PageTimeoutError(PageScriptError):
    """A page call did not return in time (an endless script); the browser was restarted."""


class BrowserCrashedError(RuntimeError):
    """The browser or the page's renderer died; the next call relaunches it."""


@dataclass
class _Shared:
    playwright: Playwright | None = None
    browser: Browser | None = None
    users: int = 0
    thread: int | None = None
    launches: int = 0
    marker: str = ""


_shared = _Shared()
_lock = threading.Lock()


def _browser() -> Browser:
    """The process's browser, launched (or relaunched after a crash) on demand."""
    if _shared.playwright is None:
        _shared.playwright = sync_playwright().start()
        _shared.thread = threading.get_ident()
    elif _shared.thread != threading.get_ident():
        raise RuntimeError("qweb environments of one process must be used from the thread that created the first one")
    if _shared.browser is None or not _shared.browser.is_connected():
        if _shared.browser is not None:
            logger.warning("browser disconnected; relaunching")
        _shared.marker = uuid.uuid4().hex
        _shared.browser = launch_browser(_shared.playwright, marker=_shared.marker)
        _shared.launches += 1
    return _shared.browser


def browser_processes() -> list[int]:
    """Process ids of this process's Chromium (main process first); empty if none runs."""
    return browser_pids(_shared.marker) if _shared.marker else []


def kill_browser() -> int:
    """SIGKILL this process's Chromium; returns how many processes were signalled."""
    n = 0
    for pid in browser_processes():
        try:
            os.kill(pid, signal.SIGKILL)
            n += 1
        except ProcessLookupError:
            pass
    return n


def browser_alive() -> bool:
    """Whether the shared browser is connected."""
    return _shared.browser is not None and _shared.browser.is_connected()


class Watchdog:
    """Kills the browser when a page call overruns its deadline.

    Playwright's synchronous ``evaluate`` cannot be cancelled, and a page stuck in an
    endless loop never answers; killing Chromium makes the call fail at once.
    """

    def __init__(self) -> None:
        self._deadline: float | None = None
        self._cond = threading.Condition()
        self.fired = False
        self._thread = threading.Thread(target=self._run, name="qweb-watchdog", daemon=True)
        self._thread.start()

    def arm(self, seconds: float) -> None:
        """Start timing a call."""
        with self._cond:
            self.fired = False
            self._deadline = time.monotonic() + seconds
            self._cond.notify()

    def disarm(self) -> None:
        """The call returned."""
        with self._cond:
            self._deadline = None

    def _run(self) -> None:
        with self._cond:
            while True:
                if self._deadline is None:
                    self._cond.wait()
                    continue
                left = self._deadline - time.monotonic()
                if left > 0:
                    self._cond.wait(left)
                    continue
                self._deadline = None
                self.fired = True
                logger.warning("page call overran its deadline; killing the browser")
                kill_browser()


_watchdog: Watchdog | None = None


def watchdog() -> Watchdog:
    """The process's watchdog (started on first use)."""
    global _watchdog
    if _watchdog is None:
        _watchdog = Watchdog()
    return _watchdog


def browser_launches() -> int:
    """How many times this process has launched Chromium (tests watch relaunches)."""
    return _shared.launches


@dataclass
class PageSession:
    """A sandboxed context with one page, owned by one environment.

    Attributes:
        mounts: URL prefix -> folder served under the local origin.
        width: viewport width in CSS pixels.
        height: viewport height.
    """

    mounts: dict[str, Path]
    init_scripts: tuple[Path | str, ...] = ()
    width: int = 340
    height: int = 440
    context: BrowserContext | None = None
    page: Page | None = None
    errors: list[str] = field(default_factory=list)
    sandbox: Sandbox | None = None
    crashed: bool = False
    _registered: bool = False

    def open(self) -> Page:
        """The live page, (re)creating the context if the browser went away."""
        with _lock:
            if not self._registered:
                _shared.users += 1
                self._registered = True
            alive = self.page is not None and not self.page.is_closed() and not self.crashed
            if alive and browser_alive():
                return self.page
            self._drop_context()
            browser = _browser()
            self.sandbox = Sandbox(dict(self.mounts))
            self.context = new_context(browser, self.sandbox, self.width, self.height)
            for script in self.init_scripts:
                # A Path is a script file; a str is script source (e.g. a form spec as JSON data).
                if isinstance(script, Path):
                    self.context.add_init_script(path=str(script))
                else:
                    self.context.add_init_script(script=script)
            # Pages may not open windows that escape the environment.
            self.context.on("page", self._on_new_page)
            self.page = self.context.new_page()
            self.page.on("pageerror", lambda exc: self.errors.append(str(exc)))
            self.page.on("crash", self._on_crash)
            self.crashed = False
            return self.page

    def _on_crash(self, page: Page) -> None:
        logger.warning("page renderer crashed")
        self.crashed = True

    def _on_new_page(self, page: Page) -> None:
        if page is not self.page and self.page is not None:
            logger.warning("closing a window the page tried to open: %s", page.url)
            page.close()

    def _drop_context(self) -> None:
        if self.context is not None:
            try:
                self.context.close()
            except Exception:  # noqa: BLE001 - a dead browser fails to close; nothing to keep
                logger.debug("context close failed", exc_info=True)
        self.context = None
        self.page = None

    def take_errors(self) -> list[str]:
        """Page errors since the last call."""
        errs, self.errors = self.errors, []
        return errs

    def close(self) -> None:
        """Close this session's context; the last user closes the browser too. Safe twice."""
        with _lock:
            self._drop_context()
            if not self._registered:
                return
            self._registered = False
            _shared.users -= 1
            if _shared.users <= 0:
                _shared.users = 0
                if _shared.browser is not None:
                    try:
                        _shared.browser.close()
                    except Exception:  # noqa: BLE001
                        logger.debug("browser close failed", exc_info=True)
                    _shared.browser = None
                if _shared.playwright is not None:
                    _shared.playwright.stop()
                    _shared.playwright = None
                    _shared.thread = None
