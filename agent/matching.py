"""Word matches of a page with its instruction: the string work behind the shallow encoding and the overlaps.

``Matches`` records, per element and field, the overlap words and the shallow similarity features
(Jaccard, subset, superset, exact match of a field's key or value with each attribute's words);
the helpers read the words a match compares (case folded, split spellings joined), which field's
value an element holds, and the value slots. ``agent.encoding`` turns these into tensors.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from agent.vocab import tokenize
from browser_env.elements import ELEMENT_ATTRIBUTES as ATTRIBUTES

N_SIMILARITIES = 4
"""Word-level similarities per (field part, attribute): Jaccard, subset, superset, exact match."""
SIMILARITIES = ("jaccard", "subset", "superset", "exact")


def similarities(part: set[str], part_seq: tuple[str, ...], attr: set[str],
                 attr_seq: tuple[str, ...]) -> tuple[float, float, float, float]:
    """Jaccard, subset (part within attr), superset (attr within part), exact match."""
    inter = len(part & attr)
    if inter == 0:
        return 0.0, 0.0, 0.0, 0.0
    union = len(part) + len(attr) - inter
    return (inter / union, float(inter == len(part)), float(inter == len(attr)),
            float(part_seq == attr_seq))


class Matches:
    """Word matches of one observation's elements with its instruction fields (sparse lists)."""

    def __init__(self, fields: tuple[dict[str, Any], ...], n_tok: int, keep_case: bool = False,
                 words_of: Callable[[str, bool], list[str]] = tokenize) -> None:
        self.n_tok = n_tok
        self.keys = [words_of(str(f["key"]), keep_case) for f in fields]
        self.values = [words_of(str(f["value"]), keep_case) for f in fields]
        # Per field: ((key set, key sequence), (value set, value sequence)).
        self.parts = [((set(k), tuple(k)), (set(v), tuple(v))) for k, v in zip(self.keys, self.values, strict=True)]
        self.field_words = [set(k) | set(v) for k, v in zip(self.keys, self.values, strict=True)]
        self.all_words: set[str] = set().union(*self.field_words)
        self.ov_pos: list[tuple[int, int]] = []
        self.ov_tok: list[str] = []
        self.ov_w: list[float] = []
        self.sh_pos: list[tuple[int, int, int]] = []
        self.sh_val: list[float] = []

    def add_element(self, i: int, attributes: list[list[str]]) -> None:
        """Record element ``i``'s overlaps and shallow features; ``attributes``: its words per attribute."""
        n_attr = len(ATTRIBUTES)
        for f, fwords in enumerate(self.field_words):
            overlaps: list[list[str]] = []  # the overlap words of each attribute that has some
            for a, words in enumerate(attributes):
                if not words or fwords.isdisjoint(words):
                    continue
                overlaps.append(list(dict.fromkeys(w for w in words if w in fwords))[: self.n_tok])
                attr, attr_seq = set(words), tuple(words)
                for p, (part, part_seq) in enumerate(self.parts[f]):
                    base = (p * n_attr + a) * N_SIMILARITIES
                    for k, sim in enumerate(similarities(part, part_seq, attr, attr_seq)):
                        if sim:
                            self.sh_pos.append((i, f, base + k))
                            self.sh_val.append(sim)
            for common in overlaps:
                w = 1.0 / (len(common) * len(overlaps))
                self.ov_pos.extend((i, f) for _ in common)
                self.ov_tok.extend(common)
                self.ov_w.extend(w for _ in common)


def field_within(words: tuple[str, ...], field_values: list[tuple[str, ...]]) -> int:
    """The first field whose (non-empty) words run, in order, inside ``words``; -1 for none.

    A box that holds the menu label "Abu Dhabi, United Arab Emirates (AUH)" holds the
    instruction's "AUH" in the sense the page judges it (the airport is the same).
    """
    for f, value in enumerate(field_values):
        k = len(value)
        if k and any(words[j:j + k] == value for j in range(len(words) - k + 1)):
            return f
    return -1


def joined(words: list[str], targets: set[str]) -> list[str]:
    """``words`` with each adjacent pair that joins into a word of ``targets`` read as that word.

    The page's "User name" or "E-mail" then matches the instruction's key ``username`` or
    ``email``, which no whole-word comparison of the two spellings sees.
    """
    out: list[str] = []
    i = 0
    while i < len(words):
        if i + 1 < len(words) and words[i] + words[i + 1] in targets:
            out.append(words[i] + words[i + 1])
            i += 2
        else:
            out.append(words[i])
            i += 1
    return out


def match_words(attributes: list[list[str]], fold: bool, join: set[str] | None) -> list[list[str]]:
    """The words each attribute is matched with: folded to lower case, split spellings of ``join`` joined."""
    matched = [[w.lower() for w in words] for words in attributes] if fold else attributes
    if join is not None:
        matched = [joined(words, join) if len(words) > 1 else words for words in matched]
    return matched


def value_slots(values: list[list[str]]) -> dict[str, str]:
    """Each word of the fields' values -> the slot of the first field whose value has it.

    A slot ("<value 0>") is no word tokenize can give, so no page text becomes one.
    """
    slot: dict[str, str] = {}
    for f, words in enumerate(values):
        for w in words:
            slot.setdefault(w, f"<value {f}>")
    return slot


def slotted(words: list[str], slot: dict[str, str]) -> list[str]:
    """``words`` with each value word replaced by its slot (``slot`` empty: unchanged)."""
    return [slot.get(w, w) for w in words] if slot else words


def value_runs(values: list[list[str]]) -> list[tuple[tuple[str, ...], str]]:
    """Each field's (non-empty) value words and its slot, longest first (ties: the first field)."""
    runs = [(tuple(words), f"<value {f}>") for f, words in enumerate(values) if words]
    return sorted(runs, key=lambda run: -len(run[0]))


def slotted_runs(words: list[str], runs: list[tuple[tuple[str, ...], str]]) -> list[str]:
    """``words`` with each whole run of a value's words, in order, replaced by that field's slot."""
    if not runs:
        return words
    firsts = {r[0][0] for r in runs}
    out: list[str] = []
    i = 0
    while i < len(words):
        run = next((r for r in runs if tuple(words[i:i + len(r[0])]) == r[0]), None) if words[i] in firsts else None
        if run is None:
            out.append(words[i])
            i += 1
        else:
            out.extend(run[1] for _ in run[0])
            i += len(run[0])
    return out


class Slots:
    """The value slots of one observation (``QWebConfig.value_slots``): which words are embedded as a field's slot.

    Per word (``whole`` False): every word of a value, wherever it occurs. Whole (``whole_value_slots``):
    only a run of all of a value's words, in order; an element's overlap words are slots only where
    one of its attributes holds such a run, so the handle "ivan22" keeps "22" when the value is
    "carter22". ``fold``: overlap words are matched in lower case (``QWebConfig.fold_matches``).
    """

    def __init__(self, values: list[list[str]], on: bool, whole: bool, fold: bool) -> None:
        self.slot = value_slots(values) if on else {}
        # The overlap words are folded: the first field's slot wins.
        self.overlap_slot = {w.lower(): s for w, s in reversed(self.slot.items())} if fold else self.slot
        self.runs = value_runs(values) if on and whole else None
        self.run_words = [tuple(w.lower() for w in r) if fold else r for r, _ in self.runs or ()]
        self.plain: list[int] = []

    def words(self, words: list[str]) -> list[str]:
        """``words`` as embedded."""
        return slotted_runs(words, self.runs) if self.runs is not None else slotted(words, self.slot)

    def add_overlaps(self, start: int, end: int, matched: list[list[str]]) -> None:
        """Overlap entries ``start:end`` are one element's, whose attributes' matched words are ``matched``."""
        if self.runs is not None and all(field_within(tuple(words), self.run_words) < 0 for words in matched):
            self.plain.extend(range(start, end))

    def overlaps(self, words: list[str]) -> list[str]:
        """The overlap words as embedded."""
        out = list(slotted(words, self.overlap_slot))
        for j in self.plain:
            out[j] = words[j]
        return out
