"""Numbers on a page that a word match cannot compare: month names as numbers, and the least and greatest.

Two optional inputs of the encoding (``QWebConfig.month_numbers``, ``QWebConfig.number_ranks``):

- A date in an instruction is often written ``10/09/2016`` while a calendar shows "October 2016"; with
  ``month_numbers`` a month's name or abbreviation is followed by its number wherever it is read
  (instruction and page), so the header of the right month shares the instruction's "10".
- "Book the cheapest flight" asks which of several prices is least; a word match says only which
  words two strings share. With ``number_ranks`` each element carries two flags: its number is the
  least, or the greatest, among the elements of the same tag and class that hold a number (a results
  list's prices, its durations). A duration such as "5h 23m" reads as minutes.
- "The shortest flight" asks for a whole result, while its duration and the button that books it are
  different elements. With ``superlatives`` each element carries one more flag: it lies in the record
  (the largest subtree holding one number of its group) of the number an instruction's superlative asks
  for ("cheapest": the least price, "shortest": the least duration, "latest": the greatest time).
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


SUPERLATIVES = {**dict.fromkeys(("cheapest",), ("price", False)), **dict.fromkeys(("priciest",), ("price", True)),
                "shortest": ("duration", False), "longest": ("duration", True),
                "earliest": ("time", False), "latest": ("time", True),
                **dict.fromkeys(("smallest", "lowest", "least", "fewest", "minimum"), ("number", False)),
                **dict.fromkeys(("largest", "biggest", "highest", "greatest", "most", "maximum"), ("number", True))}
"""An instruction's superlative -> (the kind of number it compares, whether it asks for the greatest)."""
_PRICE = re.compile(r"[$\u20ac\u00a3]\s*\d|\d\s*(?:usd|eur|dollars?)\b", re.IGNORECASE)
_TIME = re.compile(r"\b(\d{1,2}):(\d{2})\s*([ap]\.?m\.?)?", re.IGNORECASE)


def kind_and_value(text: str) -> tuple[str, float] | None:
    """The kind of number ``text`` shows (duration, price, time of day, number) and its value, or None."""
    time = _TIME.search(text)
    if time and not _DURATION.search(text):
        hours = int(time.group(1)) % 12 if time.group(3) else int(time.group(1))
        pm = bool(time.group(3)) and time.group(3).lower().startswith("p")
        return "time", 60.0 * (hours + 12 * pm) + int(time.group(2))
    value = number_of(text)
    if value is None:
        return None
    return ("duration" if _DURATION.search(text) else "price" if _PRICE.search(text) else "number"), value


def _chains(parent: np.ndarray) -> list[list[int]]:
    """Each element's index, then its ancestors' (bounded: a malformed parent cycle ends)."""
    chains = []
    for i in range(len(parent)):
        chain, j = [], i
        while j >= 0 and len(chain) <= len(parent):
            chain.append(j)
            j = int(parent[j])
        chains.append(chain)
    return chains


def _record(member: int, members: list[int], parent: np.ndarray, chains: list[list[int]]) -> int:
    """The highest ancestor of ``member`` (or itself) that holds no other of ``members``."""
    holding: dict[int, int] = {}
    for m in members:
        for a in chains[m]:
            holding[a] = holding.get(a, 0) + 1
    record = member
    while int(parent[record]) >= 0 and holding.get(int(parent[record]), 0) == 1:
        record = int(parent[record])
    return record


def superlative_records(elements: list[dict[str, Any]], parent: np.ndarray, words: list[str]) -> np.ndarray:
    """(N,) uint8: whether each element lies in the record of a number one of ``words`` asks for.

    For each superlative among ``words`` and each (tag, class) group whose numbers are all of its kind
    (any kind for "smallest", "largest", ...), at least two and not all equal: the least or greatest
    member's record is its highest ancestor holding no other member of the group, and every element
    in that subtree is flagged. ``parent`` holds each element's parent index (-1 for none).
    """
    out = np.zeros(len(elements), dtype=np.uint8)
    asked = {SUPERLATIVES[w.lower()] for w in words if w.lower() in SUPERLATIVES}
    groups: dict[tuple[str, str], list[tuple[int, str, float]]] = {}
    for i, el in enumerate(elements if asked else ()):
        found = kind_and_value(str(el.get("text", "")))
        if found is not None:
            groups.setdefault((str(el.get("tag", "")), str(el.get("class", ""))), []).append((i, *found))
    chains = _chains(parent) if groups else []
    for kind, greatest in asked:
        for members in groups.values():
            values = [v for _, k, v in members if kind in ("number", k)]
            if len(values) < max(2, len(members)) or min(values) == max(values):
                continue
            target = max(values) if greatest else min(values)
            for m, _, v in members:
                if v == target:
                    record = _record(m, [i for i, _, _ in members], parent, chains)
                    out[[i for i, chain in enumerate(chains) if record in chain]] = 1
    return out
