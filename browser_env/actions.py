"""The paper's composite action as data: Click(element) and Type(element, field)."""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any


class ActionKind(enum.IntEnum):
    """What to do with the chosen element (paper section 3, the C node)."""

    CLICK = 0
    TYPE = 1


@dataclass(frozen=True)
class WebAction:
    """An action addressed by element ref rather than by index.

    Attributes:
        kind: click or type.
        ref: the element's ref (stable within an episode).
        field: index of the instruction field whose value is typed; ignored for clicks.
    """

    kind: ActionKind
    ref: int
    field: int = 0


def action_dict(row: Sequence[int] | Any) -> dict[str, int]:
    """The env's action dict of an action row ``(element, kind, field)`` (a sequence or a (3,) tensor).

    The one place the agent's rows and the env's dicts meet: the trainer, the greedy policy and a
    resumed episode's replay all convert through here and :func:`action_row`.
    """
    element, kind, field = (int(x) for x in (row.tolist() if hasattr(row, "tolist") else row))
    return {"element": element, "kind": kind, "field": field}


def action_row(action: dict[str, Any]) -> tuple[int, int, int]:
    """The row ``(element, kind, field)`` of an env action dict (``field`` 0 when absent)."""
    return int(action["element"]), int(action["kind"]), int(action.get("field", 0))
