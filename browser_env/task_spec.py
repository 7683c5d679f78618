"""What a task is: its metadata record, the error for an unknown one, and where the pages live.

Apart from the registry (``browser_env.tasks``) so that every task source (the bundled pages,
the official MiniWoB++ package in ``browser_env.official``) builds the same record without
importing the registry that lists them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path


class UnknownTaskError(KeyError):
    """A task id that no source provides."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable
        return str(self.args[0])


@dataclass(frozen=True)
class TaskSpec:
    """Metadata of one task page.

    Attributes:
        name: task id, e.g. ``click-button``.
        page: path of the page relative to its mount root.
        root: the folder served to the browser for this task.
        description: what the page shows.
        instruction: the instruction fields and where their values come from.
        success: what counts as success.
        max_steps: step limit; reaching it ends the episode ``terminated``, a failure.
        max_fields: the most fields an instruction has.
        instruction_space: number of distinct instructions, None if unknown.
        trivial: whether a random policy is expected to succeed often.
        source: ``bundled`` for our pages, ``miniwob`` for the official package's.
        mount: URL prefix under which ``root`` is served.
        init_scripts: extra scripts injected into the page before its own (after the driver),
            e.g. an adapter giving official pages the qweb runtime protocol.
        fields_from_utterance: turns the utterance into ordered (key, value) fields when the
            page does not supply them (official tasks use the package's field extractor).
        reload_on_reset: load the page afresh for every episode (user forms).
        deterministic: whether a seed gives the same episode every time.
        note: why a task is not deterministic, or other caveats.
        label_names: observe each form control's accessible name (its ``<label>``'s words,
            ``aria-labelledby``, ``aria-label``, ``title``) in its ``aria_label`` attribute, as
            a screen reader reads it; else ``aria-label`` or ``title`` only. The form pages
            (the form families and user forms) do, where a label beside a box names it.
        potential: whether the page reports a potential of its state (the goal items held),
            which reward augmentation (section 4.2) needs; an official page reports one only on
            the tasks of ``official.POTENTIAL_TASKS``.
        settle_ms: after each action's ``step_ms``, let the page answer it: the timers the action
            made run while due within this many virtual ms (0: off). Official book-flight's
            autocomplete searches 300 ms after the last key, so without it the menu of airports
            is not on the page the action returns (``official.SETTLE_TASKS``).
    """

    name: str
    page: str
    root: Path
    description: str
    instruction: str
    success: str
    max_steps: int
    max_fields: int
    instruction_space: int | None = None
    trivial: bool = False
    source: str = "bundled"
    mount: str = "/miniwob"
    init_scripts: tuple[Path | str, ...] = ()
    reload_on_reset: bool = False
    fields_from_utterance: Callable[[str], list[tuple[str, str]]] | None = field(default=None, compare=False)
    deterministic: bool = True
    note: str = ""
    label_names: bool = False
    potential: bool = True
    settle_ms: int = 0

    def to_dict(self) -> dict:
        """JSON-able metadata (for ``qweb tasks --json``)."""
        return {
            "name": self.name,
            "source": self.source,
            "description": self.description,
            "instruction": self.instruction,
            "success": self.success,
            "max_steps": self.max_steps,
            "max_fields": self.max_fields,
            "instruction_space": self.instruction_space,
            "trivial": self.trivial,
            "deterministic": self.deterministic,
            "note": self.note,
            "label_names": self.label_names,
            "potential": self.potential,
            "settle_ms": self.settle_ms,
        }


def pages_root() -> Path:
    """The installed ``miniwob_html`` folder."""
    return Path(str(resources.files("miniwob_html")))


# The virtual clock every page runs on (bundled pages load it with a script tag; user forms
# and official pages get it injected before their runtime or adapter).
CLOCK_JS = pages_root() / "core" / "clock.js"
