"""One shared headless Chromium per process; one context and page per environment.

Launching Chromium costs about half a second, so environments in one process
share a browser (each in its own context, which isolates storage and routes).
A crashed browser is noticed and relaunched on the next page request.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass, field
from pathlib import Path

from playwright.sync_api import Browser, BrowserContext, Page, Playwright, sync_playwright

from browser_env.browser import Sandbox, launch_browser, new_context

logger = logging.getLogger(__name__)


class PageScriptError(RuntimeError):
    """A script on the task page threw; the message is the page's own."""


@dataclass
class _Shared:
    playwright: Playwright | None = None
    browser: Browser | None = None
    users: int = 0
    thread: int | None = None
    launches: int = 0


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
        _shared.browser = launch_browser(_shared.playwright)
        _shared.launches += 1
    return _shared.browser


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
    width: int = 340
    height: int = 440
    context: BrowserContext | None = None
    page: Page | None = None
    errors: list[str] = field(default_factory=list)
    sandbox: Sandbox | None = None
    _registered: bool = False

    def open(self) -> Page:
        """The live page, (re)creating the context if the browser went away."""
        with _lock:
            if not self._registered:
                _shared.users += 1
                self._registered = True
            alive = self.page is not None and not self.page.is_closed() and _shared.browser is not None
            if alive and _shared.browser.is_connected():
                return self.page
            self._drop_context()
            browser = _browser()
            self.sandbox = Sandbox(dict(self.mounts))
            self.context = new_context(browser, self.sandbox, self.width, self.height)
            # Pages may not open windows that escape the environment.
            self.context.on("page", self._on_new_page)
            self.page = self.context.new_page()
            self.page.on("pageerror", lambda exc: self.errors.append(str(exc)))
            return self.page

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
