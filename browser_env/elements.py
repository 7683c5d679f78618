"""What an observation says about one element: the facts the page driver and the agent share.

The page driver (``js/extract.js``, ``js/actions.js``) is handed these values when it is
loaded (``browser.driver_script``), the static extractor and the observation space read them
here, and ``agent.encoding`` imports them: each is written once, on this side of the flow.
"""

from __future__ import annotations

from typing import Any

ELEMENT_ATTRIBUTES = ("tag", "text", "value", "id", "class", "name", "type", "placeholder", "aria_label")
"""The text attributes of an element dict, in this order (the agent embeds them by index)."""

LABEL_NAMES = ("off", "labels", "nearby")
"""The ways of reading a form control's name into ``aria_label`` (``WebEnv(label_names=...)``)."""

ELEMENT_ROW_FLAGS = ("checked", "selected", "focused", "visible", "leaf")
"""The 0/1 columns of an element row (the driver's answers), after its text attributes."""

TEXT_INPUT_TYPES = frozenset(
    {"", "text", "password", "email", "search", "tel", "url", "number",
     "date", "datetime-local", "month", "time", "week"}
)
"""Values of an input's ``type`` attribute (lower-cased; "" when it has none) that take typed text."""


def takes_text(element: dict[str, Any]) -> bool:
    """Whether typing into ``element`` makes sense: text-like inputs, textareas and selects.

    The driver applies the same rule to the live element before it types (``takesText`` in
    ``js/actions.js``); it also refuses read-only and disabled controls, which an element dict
    does not show, and types into the page's own editable regions (``contenteditable``).

    Args:
        element: an element dict of an observation (its ``tag`` and ``type``).
    """
    tag = element.get("tag", "")
    if tag == "input":
        return str(element.get("type", "")).lower() in TEXT_INPUT_TYPES
    return tag in ("textarea", "select")


def driver_constants() -> dict[str, list[str]]:
    """The values the page driver is loaded with: JSON data, in a fixed order."""
    return {"attributes": list(ELEMENT_ATTRIBUTES), "text_input_types": sorted(TEXT_INPUT_TYPES),
            "row_flags": list(ELEMENT_ROW_FLAGS)}
