"""The element tree built from saved HTML, without a browser.

``WebEnv.snapshot_html()`` writes the live state the markup cannot carry (values,
visibility, boxes, focus) into ``data-qweb-*`` attributes; this module rebuilds the
same tree from such a snapshot, for traces, tests and offline work. Plain HTML works
too: values come from the markup and visibility from ``hidden``/inline styles.
"""

from __future__ import annotations

import re

import lxml.html

from browser_env.elements import ELEMENT_ATTRIBUTES

SKIP = {"script", "style", "noscript", "template", "meta", "link", "head", "title", "br"}
_SPACE = re.compile(r"\s+")
_HIDDEN_STYLE = re.compile(r"(display\s*:\s*none|visibility\s*:\s*hidden)", re.I)


def _clean(s: str | None, n: int) -> str:
    s = _SPACE.sub(" ", s or "").strip()
    return s[:n]


def _visible(el) -> bool:  # noqa: ANN001 - lxml element
    mark = el.get("data-qweb-visible")
    if mark is not None:
        return mark == "1"
    if el.get("hidden") is not None or _HIDDEN_STYLE.search(el.get("style", "")):
        return False
    return not (el.tag == "input" and (el.get("type") or "").lower() == "hidden")


def _value(el) -> str:  # noqa: ANN001
    if el.tag not in ("input", "textarea", "select"):
        return ""
    mark = el.get("data-qweb-value")
    if mark is not None:
        return mark
    if el.tag == "textarea":
        return el.text or ""
    if el.tag == "select":
        opts = el.findall(".//option")
        chosen = [o for o in opts if o.get("selected") is not None] or opts[:1]
        return (chosen[0].get("value") if chosen[0].get("value") is not None else chosen[0].text_content()) if chosen else ""
    return el.get("value", "")


def _flag(el, name: str, attr: str | None = None) -> bool:  # noqa: ANN001
    mark = el.get(f"data-qweb-{name}")
    if mark is not None:
        return mark == "1"
    return attr is not None and el.get(attr) is not None


def _own_text(el) -> str:  # noqa: ANN001
    parts = [el.text or ""]
    parts += [c.tail or "" for c in el]
    return "".join(parts)


def _options_text(el) -> str:  # noqa: ANN001
    # js/extract.js's optionsText: a leaf <select>'s options, one space apart.
    return " ".join(o.text_content() for o in el.iter("option"))


def _children(el) -> list:  # noqa: ANN001
    return [c for c in el if isinstance(c.tag, str) and c.tag not in SKIP]


# How each text attribute is read from markup, as js/extract.js reads it from the live element.
_READERS = {
    "tag": lambda el: el.tag,
    "text": lambda el: "",  # filled in once the leaves are known
    "value": _value,
    "id": lambda el: el.get("id", ""),
    "class": lambda el: _clean(el.get("class", ""), 200),
    "name": lambda el: el.get("name", ""),
    "type": lambda el: el.get("type", ""),
    "placeholder": lambda el: el.get("placeholder", ""),
    "aria_label": lambda el: _clean(el.get("aria-label") or el.get("title") or "", 200),
}
_LABEL_SKIP = {"input", "select", "textarea", "button", "script", "style"}


def _label_text(el) -> str:  # noqa: ANN001 - js/extract.js's labelText: the controls inside left out
    parts = [el.text or ""]
    for c in el:
        if isinstance(c.tag, str) and c.tag not in _LABEL_SKIP:
            parts.append(f" {_label_text(c)} ")
        parts.append(c.tail or "")
    return "".join(parts)


_NEARBY = {"input", "select", "textarea"}
_NOT_NAMED_NEARBY = {"hidden", "submit", "button", "reset", "image"}
_CONTROLS = {"input", "select", "textarea", "button"}
_NEARBY_UP = 3


def _controls_in(el, most: int) -> int:  # noqa: ANN001 - js/extract.js's controlsIn
    n = 0
    for c in el:
        if n > most:
            break
        if not isinstance(c.tag, str):
            continue
        if c.tag in _CONTROLS:
            n += not (c.tag == "input" and (c.get("type") or "").lower() == "hidden")
        elif c.tag not in SKIP:
            n += _controls_in(c, most - n)
    return n


def _nearby_text(el, root) -> str:  # noqa: ANN001 - js/extract.js's nearbyText
    p = el.getparent()
    for _ in range(_NEARBY_UP):
        if p is None or p is root or p.tag == "body":
            break
        if _controls_in(p, 1) > 1:
            return ""
        text = _label_text(p)
        if text.strip():
            return text
        p = p.getparent()
    return ""


def _accessible_name(el, root=None, nearby: bool = False) -> str:  # noqa: ANN001 - js/extract.js's accessibleName
    mark = el.get("data-qweb-name")
    if mark is not None:
        return mark
    doc = el.getroottree()
    named = [doc.xpath(f'//*[@id="{i}"]') for i in (el.get("aria-labelledby") or "").split() if '"' not in i]
    text = "".join(f" {_label_text(found[0])}" for found in named if found)
    if text.strip():
        return text
    if el.get("aria-label"):
        return el.get("aria-label")
    if el.tag in ("input", "select", "textarea") and not (el.tag == "input" and (el.get("type") or "").lower() == "hidden"):
        labels = [lab for lab in el.iterancestors("label") if lab.get("for") is None][:1]
        if el.get("id"):
            labels = doc.xpath(f'//label[@for="{el.get("id")}"]') + labels if '"' not in el.get("id") else labels
        text = "".join(f" {_label_text(lab)}" for lab in labels)
        if text.strip():
            return text
    if el.get("title"):
        return el.get("title")
    named_nearby = el.tag in _NEARBY and not (el.tag == "input" and (el.get("type") or "text").lower() in _NOT_NAMED_NEARBY)
    return _nearby_text(el, root) if nearby and named_nearby else ""


if set(_READERS) != set(ELEMENT_ATTRIBUTES):
    raise RuntimeError(f"static_dom reads {sorted(_READERS)}, the observation has {sorted(ELEMENT_ATTRIBUTES)}")


def extract_static(html: str, cap: int = 100, include_hidden: bool = False, text_length: int = 120,
                   label_names: bool = False, nearby_labels: bool = False) -> dict:
    """Build the element tree from HTML, as the live extractor does.

    ``label_names``: read each control's accessible name into ``aria_label``, as the live
    extractor does for a task whose ``TaskSpec.label_names`` is set; a snapshot of such a page
    carries the live names, which are read whatever ``label_names`` says. ``nearby_labels``
    (with ``label_names``): a control with no name takes the words beside it, as the live
    extractor does for ``WebEnv(label_names="nearby")``.

    Returns:
        ``{"elements": [...], "dropped": int, "hidden": int, "total": int, "cap": int}``
        with element dicts shaped like the page driver's (see docs/observation.md).
    """
    doc = lxml.html.document_fromstring(html)
    found = doc.xpath('//*[@id="area"]')
    root = found[0] if found else doc.find("body")
    out: list[dict] = []
    dropped = hidden = 0
    if root is None:
        return {"elements": out, "dropped": 0, "hidden": 0, "total": 0, "cap": cap}
    nodes = {}
    next_ref = [0]

    def ref_of(el) -> int:  # noqa: ANN001
        mark = el.get("data-qweb-ref")
        if mark is not None:
            return int(mark)
        next_ref[0] += 1
        return next_ref[0] - 1

    stack = [(root, -1, 0)]
    while stack:
        el, parent, depth = stack.pop()
        vis = _visible(el)
        if not vis and not include_hidden:
            hidden += 1
            continue
        if len(out) >= cap:
            dropped += 1
            continue
        bbox = [float(v) for v in el.get("data-qweb-bbox", "0,0,0,0").split(",")]
        node = {"ref": ref_of(el), "parent": parent, "depth": depth}
        node.update((name, _READERS[name](el)) for name in ELEMENT_ATTRIBUTES)
        if label_names or el.get("data-qweb-name") is not None:
            node["aria_label"] = _clean(_accessible_name(el, root, label_names and nearby_labels), 200)
        node.update(
            checked=_flag(el, "checked", "checked"), selected=_flag(el, "selected", "selected"),
            focused=_flag(el, "focused"), visible=vis, acted=_flag(el, "acted"), bbox=bbox, leaf=True,
        )
        out.append(node)
        nodes[node["ref"]] = el
        for c in reversed(_children(el)):
            stack.append((c, node["ref"], depth + 1))
    parents = {n["parent"] for n in out}
    for n in out:
        n["leaf"] = n["ref"] not in parents
        el = nodes[n["ref"]]
        text = _own_text(el) if not n["leaf"] else _options_text(el) if el.tag == "select" else el.text_content()
        n["text"] = _clean(text, text_length)
    return {"elements": out, "dropped": dropped, "hidden": hidden, "total": len(out) + dropped, "cap": cap}
