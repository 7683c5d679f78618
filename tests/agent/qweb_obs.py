"""Hand-made observations following docs/observation.md, for the agent tests."""

from __future__ import annotations

from typing import Any

import numpy as np


def element(ref: int, parent: int = -1, depth: int = 0, tag: str = "div", text: str = "",
            leaf: int = 1, visible: int = 1, **attrs: Any) -> dict[str, Any]:
    """An element dict with every key of docs/observation.md (``class_`` sets "class")."""
    el: dict[str, Any] = {
        "ref": ref, "parent": parent, "depth": depth, "tag": tag, "text": text,
        "value": "", "id": "", "class": "", "name": "", "type": "", "placeholder": "", "aria_label": "",
        "checked": 0, "selected": 0, "focused": 0, "visible": visible, "leaf": leaf, "acted": 0,
        "bbox": np.array([0.0, 0.0, 10.0, 10.0], dtype=np.float32),
    }
    if "class_" in attrs:
        attrs["class"] = attrs.pop("class_")
    el.update(attrs)
    return el


def observation(fields: list[tuple[str, str]], elements: list[dict[str, Any]],
                utterance: str = "") -> dict[str, Any]:
    """An observation dict from (key, value) pairs and element dicts."""
    return {
        "utterance": utterance,
        "fields": tuple({"key": k, "value": v} for k, v in fields),
        "elements": tuple(elements),
    }


def login_form() -> dict[str, Any]:
    """A login form: two text boxes, a checkbox, a hidden input and a button in a form."""
    return observation(
        [("username", "alice"), ("password", "x7Q")],
        [
            element(0, tag="form", leaf=0, id="area"),
            element(1, 0, 1, tag="label", text="Username"),
            element(2, 0, 1, tag="input", type="text", id="username", name="username"),
            element(3, 0, 1, tag="input", type="password", id="password"),
            element(4, 0, 1, tag="input", type="checkbox", id="remember"),
            element(5, 0, 1, tag="input", type="text", visible=0, id="secret"),
            element(6, 0, 1, tag="button", text="Login", leaf=0, id="subbtn", class_="btn"),
            element(7, 6, 2, tag="span", text="now"),
        ],
    )


def buttons(target: str, words: list[str], target_index: int) -> dict[str, Any]:
    """A row of buttons labelled ``words`` in a div; the instruction names ``target``."""
    els = [element(0, tag="div", leaf=0, id="area")]
    els += [element(i + 1, 0, 1, tag="button", text=w, class_="btn") for i, w in enumerate(words)]
    assert words[target_index] == target
    return observation([("target", target)], els, utterance=f"Click {target}")
