"""The element tree a recording's trace keeps for each step (``trainers.evaluation.record.summarize_elements``)."""

from __future__ import annotations

from trainers.evaluation.record import summarize_elements


def _element(ref: int, **attrs) -> dict:
    el = {"ref": ref, "parent": -1, "depth": 1, "tag": "div", "text": "", "value": "", "id": "", "class": "", "name": "",
          "type": "", "placeholder": "", "aria_label": "", "checked": 0, "selected": 0, "focused": 0, "visible": 1,
          "leaf": 1, "acted": 0}
    el.update(attrs)
    return el


def test_the_trace_keeps_every_element_with_the_words_and_flags_the_agent_read():
    # Official email-inbox pages observe up to 150 elements; the email a failed episode opened
    # was element 88, past the 60 the trace used to keep, and a box's only name was its aria_label.
    elements = [_element(i, text=f"row {i}") for i in range(120)]
    elements[88] = _element(88, text="Lorem aenean.", acted=1)
    elements[5] = _element(5, tag="input", type="text", aria_label="User name", placeholder="Pick one", checked=1)
    elements[7] = _element(7, tag="span", visible=0, **{"class": "send-forward"})
    rows = summarize_elements({"elements": elements})
    assert len(rows) == 120 and rows[88] == {"index": 88, "ref": 88, "depth": 1, "tag": "div", "text": "Lorem aenean.",
                                             "acted": 1}
    assert rows[5]["aria_label"] == "User name" and rows[5]["placeholder"] == "Pick one" and rows[5]["checked"] == 1
    assert rows[7]["class"] == "send-forward" and rows[7]["visible"] == 0
    assert "visible" not in rows[5] and "value" not in rows[5]  # only what is set
