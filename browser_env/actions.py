"""The paper's composite action as data: Click(element) and Type(element, field)."""

from __future__ import annotations

import enum
from dataclasses import dataclass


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
