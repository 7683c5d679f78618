"""The official MiniWoB++ tasks, served from the installed ``miniwob`` package.

With the ``miniwob`` extra installed, every task the package registers with gymnasium
(``miniwob/<name>-v1``) becomes a qweb task ``miniwob:<name>``; its gymnasium id is
``qweb/miniwob.<name>-v0`` (``gymnasium.make`` reads ``:`` as ``module:id``). The pages are
read from the package's ``html`` folder at run time and never copied here; the
adapter ``js/miniwob_adapter.js`` gives them the qweb page protocol (the shared virtual
clock ``miniwob_html/core/clock.js``, injected before it; a seeded random generator; status
from the page's raw reward). The instruction fields come from the package's own extractor
(``miniwob.fields``).

Importing this module does not import ``miniwob``; the functions raise ImportError
when the package is absent.
"""

from __future__ import annotations

import ast
import functools
import logging
import re
from dataclasses import dataclass
from pathlib import Path

from browser_env.task_spec import CLOCK_JS, TaskSpec, UnknownTaskError

logger = logging.getLogger(__name__)

PREFIX = "miniwob:"
MOUNT = "/official"
ADAPTER_JS = Path(__file__).with_name("js") / "miniwob_adapter.js"
DEFAULT_MAX_FIELDS = 4

# Extractors that are plain functions (not the package's regex extractor) do not say
# their keys; these bounds come from the pages' generators.
_FUNCTION_MAX_FIELDS = {
    "click-checkboxes": 7,  # up to 6 targets + button
    "click-checkboxes-large": 13,  # up to 12 targets + button
    "click-checkboxes-soft": 6,  # up to 5 targets + button
    "click-checkboxes-transfer": 7,
    "click-shape": 4,  # size, color, type, target
    "count-shape": 4,
    "enter-time": 1,
    "use-autocomplete": 2,
    "use-autocomplete-nodelay": 2,
}

# Why a task's episode is not a function of its seed under the adapter (the virtual
# clock already fixes what depends on time: timeouts, Date strings, animations run
# by timers). State that survives core.startEpisodeReal() is the common cause, since
# the page is not reloaded between episodes.
_NONDETERMINISTIC = {
    "flight.AA": "the task is a whole airline site in an iframe, loaded asynchronously on every episode; "
    "the qweb extractor does not enter iframes, so the agent sees only the wrapper",
    "flight.Alaska": "the task is a whole airline site in an iframe, loaded asynchronously on every episode; "
    "the qweb extractor does not enter iframes, so the agent sees only the wrapper",
    "flight.Alaska-auto": "the task is a whole airline site in an iframe, loaded asynchronously on every episode; "
    "the qweb extractor does not enter iframes, so the agent sees only the wrapper",
    "drag-cube": "the cube's physics state (torque) is not cleared by the page's reset",
    "choose-date": "the jQuery UI datepicker keeps its month and state across episodes",
    "choose-date-easy": "the jQuery UI datepicker keeps its month and state across episodes",
    "choose-date-medium": "the jQuery UI datepicker keeps its month and state across episodes",
    "choose-date-nodelay": "the jQuery UI datepicker keeps its month and state across episodes",
    "book-flight": "the package reports the datepicker's today highlight and time strings vary; the virtual "
    "clock fixes the date, the datepicker widget state is not reset",
    "book-flight-nodelay": "the package reports the datepicker's today highlight and time strings vary; the virtual "
    "clock fixes the date, the datepicker widget state is not reset",
    "click-dialog": "jQuery UI dialogs are destroyed and rebuilt each episode; the package reports the random "
    "stream can desynchronise",
    "click-dialog-2": "jQuery UI dialogs are destroyed and rebuilt each episode; the package reports the random "
    "stream can desynchronise",
    "click-pie": "the pie widget draws a varying number of random numbers per episode",
    "click-pie-nodelay": "the pie widget draws a varying number of random numbers per episode",
    "click-scroll-list": "a retry loop draws a varying number of random numbers; native select layout",
    "scroll-text-2": "the scroll position it asks for depends on font rendering (differs between machines)",
    "search-engine": "the pagination plugin's state leaks across episodes",
    "phone-book": "the pagination plugin's state leaks across episodes",
    "order-food": "the menu's item images are created each episode and load asynchronously, so the layout "
    "seen after a step depends on load timing",
    "stock-market": "the price label shows the last episode's price until the first tick 100 ms in",
}

# Tasks the package marks nondeterministic for reasons the adapter removes.
_MADE_DETERMINISTIC = {
    "terminal": "the virtual clock fixes its Date string and cursor blink",
    "social-media": "the adapter resets scroll positions between episodes",
    "social-media-all": "the adapter resets scroll positions between episodes",
    "social-media-some": "the adapter resets scroll positions between episodes",
    "scroll-text": "the adapter blurs the focus and resets the textarea between episodes",
}

# Continuous-score tasks rarely reach the full raw reward that counts as success.
_CONTINUOUS = ("bisect-angle", "circle-center")
_UTTERANCE_WORDS = ("email-inbox-forward-nl", "email-inbox-forward-nl-turk", "email-inbox-nl-turk")
"""Tasks whose package extractor never gives a field (natural-language instructions, by design):
their instruction is the utterance's words, each its own field (``word 1`` ... ``word 8``), so the
encoder reads them like any field and Type can type any one word (a name, say)."""
UTTERANCE_WORD_FIELDS = 8
"""The most word fields: the general preset's network reads 8 fields (``model.max_fields``). Of the 100
test-block instructions of each -nl task (forward-nl, forward-nl-turk, nl-turk), 51, 52 and 48 were
longer: their function words went; of those, 0, 18 and 23 lost their role words too, and 0, 0 and 3
words beyond the 8th."""
_FUNCTION_WORDS = frozenset("the a an and or it its that this these them their there please then me you your i my "
                            "his her our is are be can could would will need needs".split())
"""Words dropped from a long utterance first; then, if it is still too long, ``_ROLE_WORDS``."""
_ROLE_WORDS = frozenset("to from by for of in on with at as".split())


def utterance_words(utterance: str, most: int = UTTERANCE_WORD_FIELDS) -> list[str]:
    """The words of ``utterance`` that fit ``most`` fields, in order.

    All of them when they fit, else without function words, else without role words ("to", "from")
    too, else the first ``most``.
    """
    words = re.findall(r"[^\s.,;:!?\"']+(?:'[^\s.,;:!?\"']+)?", utterance)
    for drop in (_FUNCTION_WORDS, _FUNCTION_WORDS | _ROLE_WORDS):
        if len(words) <= most:
            break
        words = [w for w in words if w.lower() not in drop]
    return words[:most]
POTENTIAL_TASKS = ("social-media-all", "book-flight", "book-flight-nodelay")
"""Official tasks whose potential (reward augmentation) qweb reads from the page's DOM (js/miniwob_adapter.js
POTENTIALS); every other official page has no goal items and reports 0."""

SETTLE_TASKS = {"book-flight": 1000}
"""Official tasks whose pages answer an action later than the step's 100 virtual ms, and the ms the env
waits for that answer (``TaskSpec.settle_ms``): book-flight's airport menus open 300 ms after the last
key and its calendar fades in over 400 ms (book-flight-nodelay has neither delay). In the package's
env, whose steps take real time, the menu is there a step or two later; under the virtual clock the
agent saw it only three steps later, and only if it had not left the box."""


@dataclass(frozen=True)
class PackageFields:
    """The package's field extractor for one task, as ordered (key, value) string pairs.

    A dataclass rather than a closure so that a TaskSpec pickles (vector envs).
    """

    task: str

    def __call__(self, utterance: str) -> list[tuple[str, str]]:
        """Fields of ``utterance``; empty (with a warning) when the package cannot parse it."""
        from miniwob.fields import get_field_extractor

        if self.task in _UTTERANCE_WORDS:
            return [(f"word {i + 1}", w) for i, w in enumerate(utterance_words(utterance))]
        try:
            pairs = get_field_extractor(self.task)(utterance)
        except ValueError as exc:
            logger.warning("miniwob:%s: the package's extractor failed on %r: %s", self.task, utterance, exc)
            return []
        return [(str(k), str(v)) for k, v in pairs]


def html_root() -> Path:
    """The installed package's ``html`` folder (raises ImportError without the package)."""
    try:
        import miniwob
    except ImportError as exc:
        raise ImportError("official MiniWoB++ tasks need the miniwob package: pip install 'qweb[miniwob]'") from exc

    return Path(miniwob.__file__).parent / "html"


@functools.cache
def official_names() -> tuple[str, ...]:
    """Names of the tasks the ``miniwob`` package registers, sorted (cheap: no selenium)."""
    from gymnasium.envs.registration import registry

    html_root()  # importing the package registers miniwob/<name>-v1

    names = [k[len("miniwob/") :].rsplit("-v", 1)[0] for k in registry if k.startswith("miniwob/")]
    return tuple(sorted(set(names)))


def page_path(name: str) -> str:
    """The page of task ``name`` relative to the package's ``html`` folder."""
    if name.startswith("flight."):
        return f"flight/{name.removeprefix('flight.')}/wrapper.html"
    return f"miniwob/{name}.html"


@functools.cache
def _docs() -> dict[str, dict[str, str]]:
    """Sections of each package env class docstring (``## Description`` ...), by subdomain.

    Read with ``ast`` so that listing tasks never imports the package's selenium env.
    """
    out: dict[str, dict[str, str]] = {}
    for path in sorted((html_root().parent / "envs").glob("*_envs.py")):
        for node in ast.parse(path.read_text()).body:
            if not isinstance(node, ast.ClassDef):
                continue
            sub = next((s.value.value for s in node.body if isinstance(s, ast.Assign)
                        and any(getattr(t, "id", "") == "subdomain" for t in s.targets)
                        and isinstance(s.value, ast.Constant)), None)
            if sub:
                out[sub] = _sections(ast.get_docstring(node) or "")
    return out


def _sections(doc: str) -> dict[str, str]:
    parts = re.split(r"^## +(.+)$", doc, flags=re.M)
    out = {}
    for i in range(1, len(parts) - 1, 2):
        body = parts[i + 1].strip()
        bullets = re.findall(r"^\* +(.+)$", body, flags=re.M)
        # A bullet list (utterance fields) reads as a comma list; prose as one line.
        out[parts[i].strip().lower()] = ", ".join(bullets) if bullets and body.startswith("*") else " ".join(body.split())
    return out


def max_fields(name: str) -> int:
    """The most fields the package's extractor gives for task ``name``."""
    from miniwob.fields import get_field_extractor

    if name in _FUNCTION_MAX_FIELDS:
        return _FUNCTION_MAX_FIELDS[name]
    if name in _UTTERANCE_WORDS:
        return UTTERANCE_WORD_FIELDS
    if name.startswith("flight."):
        return 8
    try:
        fn = get_field_extractor(name)
    except KeyError:
        return DEFAULT_MAX_FIELDS
    cells = dict(zip(fn.__code__.co_freevars, (c.cell_contents for c in fn.__closure__ or ()), strict=True))
    if "keys" in cells:  # the package's create_regex_field_extractor
        return max(1, len(cells["keys"]))
    if name.startswith("email-inbox"):
        from miniwob.fields import EMAIL_INBOX_PATTERNS

        return max(len(keys) for _, _, keys in EMAIL_INBOX_PATTERNS)
    return DEFAULT_MAX_FIELDS


def _spec(name: str, root: Path, package_flags: dict[str, bool]) -> TaskSpec:
    doc = _docs().get(name, {})
    n_fields = max_fields(name)
    flagged = package_flags.get(name, False) and name not in _MADE_DETERMINISTIC
    note = _NONDETERMINISTIC.get(name, "")
    if not note and flagged:
        note = "the miniwob package marks it nondeterministic"
    if name in _MADE_DETERMINISTIC:
        note = "the package marks it nondeterministic; " + _MADE_DETERMINISTIC[name]
    if name in _CONTINUOUS:
        note = (note + "; " if note else "") + "continuous score: success only at the full raw reward"
    return TaskSpec(
        name=PREFIX + name,
        page=page_path(name),
        root=root,
        description=doc.get("description", "") or f"official MiniWoB++ task {name}",
        instruction=(f"the utterance's words, one field each (at most {UTTERANCE_WORD_FIELDS}, function words dropped "
                     "first): the package's extractor gives none" if name in _UTTERANCE_WORDS else
                     "fields from the package's extractor: " + (doc.get("utterance fields", "") or "(none)")),
        success="the page's raw reward is 1 (no time decay); any other end is a failure",
        # Long enough for the task's fields plus a closing click; the page's own
        # timeout is dormant, so this limit is what ends a stalled episode.
        max_steps=max(10, 3 * (max_fields("email-inbox") if name in _UTTERANCE_WORDS else n_fields) + 3),
        max_fields=n_fields,
        source="miniwob",
        mount=MOUNT,
        init_scripts=(CLOCK_JS, ADAPTER_JS),
        fields_from_utterance=PackageFields(name),
        deterministic=name not in _NONDETERMINISTIC and not flagged,
        note=note,
        potential=name in POTENTIAL_TASKS,
        settle_ms=SETTLE_TASKS.get(name, 0),
    )


@functools.cache
def official_tasks() -> dict[str, TaskSpec]:
    """Every official task as ``miniwob:<name>`` -> TaskSpec, in name order.

    Raises:
        ImportError: the ``miniwob`` package is not installed.
    """
    from gymnasium.envs.registration import registry

    root = html_root()
    names = official_names()
    flags = {n: bool(getattr(registry.get(f"miniwob/{n}-v1"), "nondeterministic", False)) for n in names}
    specs = {}
    for name in names:
        if not (root / page_path(name)).is_file():
            logger.warning("miniwob:%s: the package has no page %s; skipped", name, page_path(name))
            continue
        specs[PREFIX + name] = _spec(name, root, flags)
    return specs


def official_task(name: str) -> TaskSpec:
    """The official task ``miniwob:<name>`` (the prefix is optional).

    Raises:
        ImportError: the ``miniwob`` package is not installed.
        UnknownTaskError: naming the official tasks.
    """
    key = name if name.startswith(PREFIX) else PREFIX + name
    tasks = official_tasks()
    if key not in tasks:
        known = ", ".join(t.removeprefix(PREFIX) for t in tasks)
        raise UnknownTaskError(f"unknown official task {name!r}; the miniwob package has: {known}")
    return tasks[key]
