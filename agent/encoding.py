"""Observation encoding: env observations to compact tensors, once per step (paper section 4.1).

``encode_observation`` does all the string work (tokenising, DOM-instruction overlaps, shallow
similarity features, action masks) so that replayed samples are never re-tokenised;
``collate`` only pads and scatters. Sparse parts (overlaps, shallow features: most element and
field pairs share no word) are stored as index/value lists and made dense in ``collate``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from agent.matching import N_SIMILARITIES, SIMILARITIES, Matches, Slots, field_within, match_words
from agent.numbers import number_ranks, superlative_records, with_month_numbers
from agent.vocab import Vocabulary, tokenize
from browser_env.elements import ELEMENT_ATTRIBUTES, takes_text
from browser_env.elements import TEXT_INPUT_TYPES as TEXT_INPUT_TYPES  # re-exported for agent.encoding users

if TYPE_CHECKING:
    from agent.config import QWebConfig

ATTRIBUTES = ELEMENT_ATTRIBUTES
"""Element attributes that are embedded and compared with the instruction, in the observation's order."""
FLAGS = ("checked", "selected", "focused", "visible", "leaf")
"""Element state flags copied from the observation."""
N_FLAGS = len(FLAGS) + 2
"""Flag features per element: ``FLAGS`` then "interactive" and "takes text"."""
INTERACTIVE_TAGS = frozenset({"button", "a", "input", "select", "textarea", "label"})
N_SHALLOW = 2 * len(ATTRIBUTES) * N_SIMILARITIES
"""Shallow features per (element, field) before siblings: (key, value) x attribute x similarity."""


def flag_count(config: QWebConfig) -> int:
    """Flags per element: N_FLAGS, then those configured, in this order.

    "acted", "least" and "greatest", "in the asked record", "is a value", "a label whose box is checked".
    """
    return (N_FLAGS + int(config.acted_flag) + 2 * int(config.number_ranks) + int(config.superlatives)
            + int(config.exact_text) + int(config.label_checked))


def whole_text_values(elements: list[dict[str, Any]], fields: list[dict[str, Any]], fold: bool) -> list[int]:
    """Per element, 1 where its whole text (trimmed) is a field's value: punctuation counts, and case unless ``fold``."""
    def norm(text: Any) -> str:
        return " ".join(str(text).split()).casefold() if fold else " ".join(str(text).split())

    values = {norm(f["value"]) for f in fields} - {""}
    return [int(norm(el.get("text", "")) in values) for el in elements]


def labels_checked(elements: list[dict[str, Any]], parent: np.ndarray) -> list[int]:
    """Per element, 1 where it is a ``<label>`` with a checked element directly inside (its box or radio)."""
    out = [0] * len(elements)
    for el, up in zip(elements, parent.tolist(), strict=True):
        if up >= 0 and el.get("checked") and elements[up].get("tag") == "label":
            out[up] = 1
    return out


def shallow_feature_index(part: str, attribute: str, similarity: str) -> int:
    """Index into the last axis of the shallow features, e.g. ("value", "text", "exact").

    ``part`` is "key" or "value"; ``attribute`` one of ATTRIBUTES; ``similarity`` one of
    SIMILARITIES ("subset": the field part's words all occur in the attribute).
    """
    p = ("key", "value").index(part)
    return (p * len(ATTRIBUTES) + ATTRIBUTES.index(attribute)) * N_SIMILARITIES + SIMILARITIES.index(
        similarity)


@dataclass
class EncodedObs:
    """One observation as small CPU tensors (N elements, F fields, A attributes, T tokens).

    Attributes:
        refs: element refs, index-aligned with the tree.
        element_tokens: (N, A, T) token ids of each attribute, 0-padded.
        element_flags: (N, flag_count(config)) uint8 state flags.
        parent: (N,) index of the parent element in the tree, -1 for none.
        key_tokens: (F, T) token ids of each field key.
        value_tokens: (F, T) token ids of each field value.
        overlap_pos: (M, 2) [element, field] of each overlap word.
        overlap_token: (M,) token id of each overlap word.
        overlap_weight: (M,) its weight in E(f, D(i)): 1 / words in its attribute's overlap /
            attributes with an overlap.
        shallow_pos: (S, 3) [element, field, feature] of each non-zero shallow feature.
        shallow_value: (S,) its value.
        element_allowed: (N,) bool, the element may be acted on.
        type_allowed: (N,) bool, the element may be typed into.
        value_field: (N,) int8 index of the first field whose value equals the element's
            value word for word (or, with ``config.value_match_within``, runs inside it), -1 for none.
    """

    refs: list[int]
    element_tokens: torch.Tensor
    element_flags: torch.Tensor
    parent: torch.Tensor
    key_tokens: torch.Tensor
    value_tokens: torch.Tensor
    overlap_pos: torch.Tensor
    overlap_token: torch.Tensor
    overlap_weight: torch.Tensor
    shallow_pos: torch.Tensor
    shallow_value: torch.Tensor
    element_allowed: torch.Tensor
    type_allowed: torch.Tensor
    value_field: torch.Tensor

    @property
    def n_elements(self) -> int:
        """Elements in the tree."""
        return len(self.refs)

    @property
    def n_fields(self) -> int:
        """Fields in the instruction."""
        return int(self.key_tokens.shape[0])

    def nbytes(self) -> int:
        """Bytes held by the tensors (what a replay buffer pays per observation)."""
        return sum(
            t.element_size() * t.numel()
            for t in (getattr(self, f.name) for f in fields(self))
            if isinstance(t, torch.Tensor)
        )


@dataclass
class ObsBatch:
    """A padded batch of encoded observations (B, N elements, F fields).

    Attributes:
        element_tokens: (B, N, A, T) long token ids.
        element_flags: (B, N, flag_count(config)) float flags.
        element_valid: (B, N) bool, not padding.
        parent: (B, N) long parent index, -1 for none.
        key_tokens: (B, F, T) long.
        value_tokens: (B, F, T) long.
        field_valid: (B, F) bool, not padding.
        overlap_element: (M,) long flat index b * N + element of each overlap word.
        overlap_field: (M,) long flat index b * F + field.
        overlap_token: (M,) long.
        overlap_weight: (M,) float.
        shallow_element: (S,) long flat index b * N + element of each non-zero shallow feature.
        shallow_field: (S,) long flat index b * F + field.
        shallow_feature: (S,) long index into the last axis of ``shallow``.
        shallow_value: (S,) float its value (``shallow`` is the same features dense).
        element_mask: (B, N) bool, element allowed.
        type_mask: (B, N) bool, typing allowed.
        value_field: (B, N) long field whose value the element holds, -1 for none (and padding).
    """

    element_tokens: torch.Tensor
    element_flags: torch.Tensor
    element_valid: torch.Tensor
    parent: torch.Tensor
    key_tokens: torch.Tensor
    value_tokens: torch.Tensor
    field_valid: torch.Tensor
    overlap_element: torch.Tensor
    overlap_field: torch.Tensor
    overlap_token: torch.Tensor
    overlap_weight: torch.Tensor
    shallow_element: torch.Tensor
    shallow_field: torch.Tensor
    shallow_feature: torch.Tensor
    shallow_value: torch.Tensor
    element_mask: torch.Tensor
    type_mask: torch.Tensor
    value_field: torch.Tensor

    @property
    def batch_size(self) -> int:
        """B."""
        return int(self.element_tokens.shape[0])

    @property
    def shallow(self) -> torch.Tensor:
        """(B, N, F, N_SHALLOW) float shallow features, dense (built on each call; the network reads the sparse lists)."""
        b, n = self.element_valid.shape
        nf = self.field_valid.shape[1]
        cell = self.shallow_element * nf + self.shallow_field % nf  # (S,) flat b * N * F + element * F + field
        dense = self.shallow_value.new_zeros(b * n * nf * N_SHALLOW)
        dense[cell * N_SHALLOW + self.shallow_feature] = self.shallow_value
        return dense.reshape(b, n, nf, N_SHALLOW)

    def to(self, device: torch.device | str) -> ObsBatch:
        """A copy with every tensor on ``device``."""
        return ObsBatch(**{f.name: getattr(self, f.name).to(device) for f in fields(self)})


def encode_observation(obs: dict[str, Any], vocab: Vocabulary, config: QWebConfig,
                       grow: bool = True) -> EncodedObs:
    """Encode an env observation (docs/observation.md) once, for the policy and the replay buffer.

    Args:
        obs: the observation dict (``fields``, ``elements``; ``utterance`` is not used).
        vocab: the vocabulary; unseen words are added while ``grow`` (see ``Vocabulary.ids``).
        config: the network config (token and field limits).
        grow: whether unseen words may get new ids.

    Returns:
        The encoded observation.

    Raises:
        ValueError: when the instruction has more than ``config.max_fields`` fields or the
            vocabulary may outgrow the embedding table.
    """
    if vocab.max_size > config.vocab_size:
        raise ValueError(f"vocabulary max_size {vocab.max_size} > config.vocab_size {config.vocab_size}")
    n_fields = len(obs["fields"])
    if n_fields > config.max_fields:
        raise ValueError(f"{n_fields} instruction fields > config.max_fields {config.max_fields}")
    n_tok, ft = config.attr_tokens, config.field_tokens
    id_dtype = np.int16 if config.vocab_size <= np.iinfo(np.int16).max else np.int32
    # fold_matches: words are embedded as written, but match the instruction's in any case (the
    # instruction's "Share" and a button whose only word is its class "share").
    fold = config.keep_case and config.fold_matches
    words_of = (lambda text, case: with_month_numbers(tokenize(text, case))) if config.month_numbers else tokenize
    matches = Matches(tuple(obs["fields"]), n_tok, config.keep_case and not fold, words_of)
    keys, values = (matches.keys, matches.values) if not fold else (
        [words_of(str(f[part]), True) for f in obs["fields"]] for part in ("key", "value"))
    key_tokens = np.zeros((n_fields, ft), dtype=id_dtype)
    value_tokens = np.zeros((n_fields, ft), dtype=id_dtype)
    # value_slots: a value's words are embedded as their field's slot wherever they occur, so a
    # name scores by being the instruction's, not by what its own embedding learnt (on
    # navigate-tree a seed failed every episode asking for one name of the 72, "Lucian").
    slots = Slots(values, config.value_slots, config.whole_value_slots, fold)
    for f in range(n_fields):
        for out, words in ((key_tokens, keys[f]), (value_tokens, values[f])):
            ids = vocab.ids(slots.words(words[:ft]), grow)
            out[f, : len(ids)] = ids

    elements = obs["elements"]
    n_el = len(elements)
    tokens = np.zeros((n_el, len(ATTRIBUTES), n_tok), dtype=id_dtype)
    flags = np.zeros((n_el, flag_count(config)), dtype=np.uint8)
    allowed = np.zeros(n_el, dtype=bool)
    typeable = np.zeros(n_el, dtype=bool)
    value_field = np.full(n_el, -1, dtype=np.int8)
    field_values = [tuple(v) for v in matches.values]
    refs: list[int] = [int(el["ref"]) for el in elements]
    index_of = {r: i for i, r in enumerate(refs)}
    parent = np.array([index_of.get(int(el["parent"]), -1) for el in elements], dtype=np.int16)
    ranks = number_ranks(elements) if config.number_ranks else None
    asked = superlative_records(elements, parent, [w for f in obs["fields"] for part in ("key", "value")
                                                   for w in tokenize(str(f[part]))]) if config.superlatives else None
    exact = whole_text_values(elements, obs["fields"], fold or not config.keep_case) if config.exact_text else None
    ticked = labels_checked(elements, parent) if config.label_checked else None
    for i, el in enumerate(elements):
        interactive, text_like = str(el.get("tag", "")) in INTERACTIVE_TAGS, takes_text(el)
        flags[i] = [int(bool(el.get(k, 0))) for k in FLAGS] + [interactive, text_like] + (
            [int(bool(el.get("acted", 0)))] if config.acted_flag else []) + ([*ranks[i]] if ranks is not None else []) + (
            [asked[i]] if asked is not None else []) + ([exact[i]] if exact is not None else []) + (
            [ticked[i]] if ticked is not None else [])
        allowed[i] = bool(el.get("visible", 1)) and (bool(el.get("leaf", 0)) or interactive)
        typeable[i] = text_like
        attributes = [words_of(str(el.get(name, "")), config.keep_case) for name in ATTRIBUTES]
        matched = match_words(attributes, fold, matches.all_words if config.join_matches else None)
        value_words = tuple(matched[ATTRIBUTES.index("value")])
        if value_words and value_words in field_values:
            value_field[i] = field_values.index(value_words)
        elif value_words and config.value_match_within:
            value_field[i] = field_within(value_words, field_values)
        for a, words in enumerate(attributes):
            if words:
                ids = vocab.ids(slots.words(words[:n_tok]), grow)
                tokens[i, a, : len(ids)] = ids
        if not matches.all_words.isdisjoint(w for words in matched for w in words):
            start = len(matches.ov_tok)
            matches.add_element(i, matched)
            slots.add_overlaps(start, len(matches.ov_tok), matched)
    if n_el and not allowed.any():
        allowed[:] = True  # nothing qualifies (e.g. all hidden): let the agent act on anything
    typeable &= allowed

    return EncodedObs(
        refs=refs,
        element_tokens=torch.from_numpy(tokens),
        element_flags=torch.from_numpy(flags),
        parent=torch.from_numpy(parent),
        key_tokens=torch.from_numpy(key_tokens),
        value_tokens=torch.from_numpy(value_tokens),
        overlap_pos=torch.tensor(matches.ov_pos, dtype=torch.int16).reshape(-1, 2),
        overlap_token=torch.tensor(vocab.ids(slots.overlaps(matches.ov_tok), grow), dtype=torch.int32),
        overlap_weight=torch.tensor(matches.ov_w, dtype=torch.float32),
        shallow_pos=torch.tensor(matches.sh_pos, dtype=torch.int16).reshape(-1, 3),
        shallow_value=torch.tensor(matches.sh_val, dtype=torch.float32),
        element_allowed=torch.from_numpy(allowed),
        type_allowed=torch.from_numpy(typeable),
        value_field=torch.from_numpy(value_field),
    )


def _flat_rows(counts: np.ndarray, size: int) -> torch.Tensor:
    """(sum(counts),) flat index ``b * size + i`` of row i of each of the stacked items b."""
    first = np.arange(len(counts)) * size - (np.cumsum(counts) - counts)  # (B,) item b's row 0, less its offset
    return torch.from_numpy(np.arange(int(counts.sum())) + np.repeat(first, counts))


def _stack(parts: list[torch.Tensor], rows: torch.Tensor, b: int, size: int, value: float = 0) -> torch.Tensor:
    """Items of different first sizes, concatenated, then put at ``rows`` of a (b, size, ...) tensor filled with ``value``."""
    src = torch.cat(parts)
    return src.new_full((b * size, *src.shape[1:]), value).index_copy_(0, rows, src).reshape(b, size, *src.shape[1:])


def collate(encoded: list[EncodedObs]) -> ObsBatch:
    """Pad encoded observations to the largest tree and instruction in the batch.

    Both padded sizes are at least 1 so that every tensor is non-empty; padding is never valid
    nor allowed. The encodings themselves are left unchanged. Each field is one concatenation and
    one indexed write into its padded tensor (not one copy per observation): a replayed pair of
    batches is 64 observations, and per-observation copies cost 3 ms of an update.
    """
    if not encoded:
        raise ValueError("collate needs at least one observation")
    b = len(encoded)
    n_el = np.array([len(e.refs) for e in encoded])
    n_f = np.array([e.key_tokens.shape[0] for e in encoded])
    n, nf = max(1, int(n_el.max())), max(1, int(n_f.max()))
    el_rows, f_rows = _flat_rows(n_el, n), _flat_rows(n_f, nf)  # (K,), (sum F,)

    def stack(name: str, rows: torch.Tensor, size: int, value: float = 0) -> torch.Tensor:
        return _stack([getattr(e, name) for e in encoded], rows, b, size, value)

    element_valid = torch.from_numpy(np.arange(n)[None, :] < n_el[:, None])  # (B, N)
    field_valid = torch.from_numpy(np.arange(nf)[None, :] < n_f[:, None])  # (B, F)
    # Sparse parts: one flat index per entry, offset by its observation's row.
    sp_rows = torch.from_numpy(np.repeat(np.arange(b), [e.shallow_value.numel() for e in encoded]))
    sp = torch.cat([e.shallow_pos for e in encoded]).long()  # (S, 3)
    ov_rows = torch.from_numpy(np.repeat(np.arange(b), [e.overlap_token.numel() for e in encoded]))
    op = torch.cat([e.overlap_pos for e in encoded]).long()  # (M, 2)
    return ObsBatch(
        element_tokens=stack("element_tokens", el_rows, n).long(),
        element_flags=stack("element_flags", el_rows, n).float(),
        element_valid=element_valid,
        parent=stack("parent", el_rows, n, -1).long(),
        key_tokens=stack("key_tokens", f_rows, nf).long(),
        value_tokens=stack("value_tokens", f_rows, nf).long(),
        field_valid=field_valid,
        overlap_element=ov_rows * n + op[:, 0],
        overlap_field=ov_rows * nf + op[:, 1],
        overlap_token=torch.cat([e.overlap_token for e in encoded]).long(),
        overlap_weight=torch.cat([e.overlap_weight for e in encoded]).float(),
        shallow_element=sp_rows * n + sp[:, 0],
        shallow_field=sp_rows * nf + sp[:, 1],
        shallow_feature=sp[:, 2],
        shallow_value=torch.cat([e.shallow_value for e in encoded]).float(),
        element_mask=stack("element_allowed", el_rows, n),
        type_mask=stack("type_allowed", el_rows, n),
        value_field=stack("value_field", el_rows, n, -1).long(),
    )
