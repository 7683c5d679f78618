"""RRND, the rule-based randomised policy that makes goal states for MetaQWeb (paper section 5.2).

RRND visits every element of the page once, in document order, re-reading the tree after
each action so that elements an action reveals (an autocomplete menu, a calendar) are
visited too, right after the element that revealed them:

- an element that takes text gets a value typed into it, drawn from the knowledge source
  the task declares (``"knowledge"`` in the task's JSON, key -> source name; the key whose
  words appear in the element's id, name, placeholder, class or label picks the source, else
  a random declared one); when the page refuses the text (a read-only date box) it is
  clicked instead;
- a member of a group whose values depend on each other (radio buttons of one name, the
  items of a list or menu, the day buttons of a calendar: leaf siblings of one tag) is
  clicked for one random member only, and the whole group counts as visited; a group that
  typing revealed (an autocomplete menu) is, with probability ``leave_typed``, left alone,
  so that the box keeps the typed name (what a user who does not pick from the menu leaves;
  without it every goal would name airports by their full menu label, never as the page's
  own instructions do);
- any other actionable element (visible, and a leaf or interactive) is clicked;
- containers and hidden elements are visited without an action, and a submit-like button
  (type submit, or a label such as Submit / Search / OK) is never clicked: it would end the
  episode.

RRND stops when every element of the current tree has been visited (or the page ends the
episode on its own), and returns the final element tree (the goal DOM) and the trajectory.
No oracle is involved.
"""

from __future__ import annotations

import ast
import json
import logging
import re
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import numpy as np

from agent.encoding import INTERACTIVE_TAGS, takes_text
from agent.vocab import tokenize
from browser_env.tasks import pages_root

logger = logging.getLogger(__name__)

SUBMIT_WORDS = frozenset({"submit", "search", "ok", "send", "book", "login", "signin", "go", "confirm", "done", "finish"})
"""Button labels RRND never clicks (they end the episode)."""


def _js_array(name: str, file: str) -> list[Any]:
    """The array literal assigned to ``window.<name>`` in ``miniwob_html/data/<file>``."""
    text = (pages_root() / "data" / file).read_text()
    match = re.search(rf"window\.{name}\s*=\s*(\[.*?\]);", text, re.S)
    if match is None:
        raise ValueError(f"{file} defines no window.{name} array")
    return ast.literal_eval(match.group(1))


@cache
def knowledge_source(name: str) -> tuple[str, ...]:
    """The values of a named knowledge source (read from the pages' own data files).

    Raises:
        ValueError: for an unknown source.
    """
    if name.startswith("airport_"):
        airports = _js_array("QWEB_AIRPORTS", "airports.js")  # [[code, city, region], ...]
        if name == "airport_names":  # each airport by its city and by its code, as the page's instructions name it
            return tuple(name for code, city, _ in airports for name in (city, code))
        column = {"airport_codes": 0, "airport_cities": 1}.get(name)
        if name == "airport_labels":
            return tuple(f"{city}, {region} ({code})" for code, city, region in airports)
        if column is not None:
            return tuple(a[column] for a in airports)
    if name == "january_2026_dates":
        return tuple(f"01/{day:02d}/2026" for day in range(1, 32))
    if name in ("words", "usernames"):
        return tuple(_js_array("QWEB_WORDS" if name == "words" else "QWEB_USERNAMES", "words.js"))
    raise ValueError(f"unknown knowledge source {name!r}")


def task_knowledge(task: str) -> dict[str, tuple[str, ...]]:
    """The knowledge a bundled task declares, key -> values; ``{"text": words}`` when it declares none."""
    path = pages_root() / "tasks" / f"{task}.json"
    declared = json.loads(path.read_text()).get("knowledge") if path.is_file() else None
    return {k: knowledge_source(v) for k, v in (declared or {"text": "words"}).items()}


def set_typed_fields(env: Any, fields: list[tuple[str, str]]) -> None:
    """Make the env's type action type these field values (and show them as the instruction)."""
    env.unwrapped.set_instruction_fields(fields)


def is_submit(el: dict[str, Any]) -> bool:
    """Whether clicking ``el`` would submit the form (and end the episode)."""
    if el.get("tag") == "input" and str(el.get("type", "")).lower() in ("submit", "image"):
        return True
    if el.get("tag") not in ("button", "input", "a"):
        return False
    words = set(tokenize(" ".join(str(el.get(k, "")) for k in ("text", "value", "id", "name"))))
    return bool(words & SUBMIT_WORDS) or "".join(words) in SUBMIT_WORDS


def actionable(el: dict[str, Any]) -> bool:
    """Visible, and a leaf or an interactive element (the encoding's rule for acting on it)."""
    return bool(el.get("visible", 1)) and (bool(el.get("leaf", 0)) or el.get("tag") in INTERACTIVE_TAGS)


def group_of(i: int, elements: tuple[dict, ...]) -> list[int]:
    """Indices of the group element ``i`` belongs to (itself alone when it is in none)."""
    el = elements[i]
    if el.get("tag") == "input" and el.get("type") in ("radio", "checkbox") and el.get("name"):
        return [j for j, o in enumerate(elements) if o.get("tag") == "input" and o.get("type") == el["type"]
                and o.get("name") == el["name"] and actionable(o)]
    if not el.get("leaf") or takes_text(el):
        return [i]
    group = [j for j, o in enumerate(elements) if o.get("parent") == el.get("parent") and o.get("tag") == el.get("tag")
             and o.get("leaf") and not takes_text(o) and actionable(o) and not is_submit(o)]
    return group if len(group) >= 2 else [i]


def source_key(i: int, elements: tuple[dict, ...], keys: list[str], rng: np.random.Generator) -> str:
    """The knowledge key for typing into element ``i``: named by its attributes or label, else random."""
    el = elements[i]
    words = set(tokenize(" ".join(str(el.get(k, "")) for k in ("id", "name", "placeholder", "class"))))
    for o in elements:  # the labels beside it
        if o.get("tag") == "label" and o.get("parent") == el.get("parent"):
            words |= set(tokenize(str(o.get("text", ""))))
    for key in keys:
        if set(tokenize(key)) <= words:
            return key
    return keys[int(rng.integers(len(keys)))]


@dataclass
class RRNDResult:
    """What one RRND run leaves behind."""

    goal: tuple[dict, ...]
    """The final element tree (the goal DOM)."""
    trajectory: list[tuple[tuple[dict, ...], dict, str | None]] = field(default_factory=list)
    """(elements before, env action, typed text or None) per step taken."""
    visited: set[int] = field(default_factory=set)
    """Refs of every element visited (acted on, or passed over)."""
    acted: list[int] = field(default_factory=list)
    """Refs acted on, in order (each at most once)."""
    ended: bool = False
    """Whether the page ended the episode before RRND was done."""


def _act(env: Any, i: int, text: str | None) -> tuple[dict, dict, bool, dict]:
    """Type ``text`` into (or, for None, click) element ``i``; fall back to a click if typing is refused."""
    if text is not None:
        set_typed_fields(env, [("rrnd", text)])
        action = {"element": i, "kind": 1, "field": 0}
        obs, _, terminated, truncated, info = env.step(action)
        if not info.get("invalid_action") or terminated or truncated:
            return obs, action, terminated or truncated, info
    action = {"element": i, "kind": 0, "field": 0}
    obs, _, terminated, truncated, info = env.step(action)
    return obs, action, terminated or truncated, info


def run_rrnd(env: Any, obs: dict, rng: np.random.Generator, knowledge: dict[str, tuple[str, ...]],
             leave_typed: float = 0.5) -> RRNDResult:
    """Run RRND from the current page state ``obs`` (just after ``env.reset``).

    Args:
        env: the web environment (``WebEnv`` or a gymnasium wrapper of it).
        obs: its current observation.
        rng: source of the random choices.
        knowledge: key -> values to type (``task_knowledge``).
        leave_typed: probability of leaving a group that typing revealed unclicked (module docstring).

    Returns:
        The goal tree and the trajectory.
    """
    result = RRNDResult(goal=obs["elements"])
    keys = list(knowledge)
    elements = obs["elements"]
    revealed: set[int] = set()  # refs that the last successful type action made appear
    while True:
        todo = [i for i, el in enumerate(elements) if el["ref"] not in result.visited]
        if not todo:
            break
        i = todo[0]
        el = elements[i]
        if not actionable(el) or is_submit(el):
            result.visited.add(el["ref"])
            continue
        group = group_of(i, elements)
        result.visited.update(elements[j]["ref"] for j in group)
        if all(elements[j]["ref"] in revealed for j in group) and rng.random() < leave_typed:
            continue
        i = group[int(rng.integers(len(group)))]
        text = None
        if takes_text(elements[i]) and keys:
            values = knowledge[source_key(i, elements, keys, rng)]
            text = values[int(rng.integers(len(values)))]
        before = elements
        obs, action, ended, _ = _act(env, i, text)
        result.acted.append(before[i]["ref"])
        result.trajectory.append((before, action, text if action["kind"] == 1 else None))
        refs_before = {e["ref"] for e in before}
        elements = obs["elements"]
        revealed = {e["ref"] for e in elements if e["ref"] not in refs_before} if action["kind"] == 1 else set()
        if ended:
            result.ended = True
            logger.info("RRND: the page ended the episode after %d actions", len(result.acted))
            break
    result.goal = elements
    return result
