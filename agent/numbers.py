"""Numbers on a page that a word match cannot compare: month names as numbers, and the least and greatest.

Two optional inputs of the encoding (``QWebConfig.month_numbers``, ``QWebConfig.number_ranks``):

- A date in an instruction is often written ``10/09/2016`` while a calendar shows "October 2016"; with
  ``month_numbers`` a month's name or abbreviation is followed by its number wherever it is read
  (instruction and page), so the header of the right month shares the instruction's "10".
- "Book the cheapest flight" asks which of several prices is least; a word match says only which
  words two strings share. With ``number_ranks`` each element carries two flags: its number is the
  least, or the greatest, among the elements of the same tag and class that hold a number (a results
  list's prices, its durations). A duration such as "5h 23m" reads as minutes.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

MONTHS = ("january", "february", "march", "april", "may", "june", "july", "august", "september", "october",
          "november", "december")
_MONTH_NUMBER = {**{m: str(i + 1) for i, m in enumerate(MONTHS)}, **{m[:3]: str(i + 1) for i, m in enumerate(MONTHS)},
                 "sept": "9"}


def with_month_numbers(words: list[str]) -> list[str]:
    """``words`` with each month name or abbreviation followed by its number ("october" -> "october", "10")."""
    out: list[str] = []
    for word in words:
        out.append(word)
        number = _MONTH_NUMBER.get(word.lower())
        if number is not None:
            out.append(number)
    return out


_DURATION = re.compile(r"\b(\d+)\s*h(?:ours?|rs?)?\b\s*(?:(\d+)\s*m(?:in(?:utes?)?)?\b)?", re.IGNORECASE)
_NUMBER = re.compile(r"-?\d[\d,]*(?:\.\d+)?")


def number_of(text: str) -> float | None:
    """The number an element's text shows: a duration ("5h 23m") in minutes, else its first number, else None."""
    duration = _DURATION.search(text)
    if duration:
        return 60.0 * int(duration.group(1)) + int(duration.group(2) or 0)
    found = _NUMBER.search(text)  # digits and commas, then an optional fraction: always a float once commas go
    return None if found is None else float(found.group().replace(",", ""))


def number_ranks(elements: list[dict[str, Any]]) -> np.ndarray:
    """(N, 2) uint8: whether each element's number is the least / the greatest of its (tag, class) group.

    A group counts when at least two of its elements hold a number and not all the same one; ties all
    carry the flag.
    """
    out = np.zeros((len(elements), 2), dtype=np.uint8)
    groups: dict[tuple[str, str], list[tuple[int, float]]] = {}
    for i, el in enumerate(elements):
        value = number_of(str(el.get("text", "")))
        if value is not None:
            groups.setdefault((str(el.get("tag", "")), str(el.get("class", ""))), []).append((i, value))
    for members in groups.values():
        values = [v for _, v in members]
        lo, hi = min(values), max(values)
        if len(members) < 2 or lo == hi:
            continue
        for i, v in members:
            out[i] = (v == lo, v == hi)
    return out
