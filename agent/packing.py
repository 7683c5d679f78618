"""The weight-free part of QWeb's forward pass: a batch's elements packed, its words listed, its LSTM plan.

A padded batch of book-flight-form holds about 2.4 times as many element slots as elements (a
few trees of 56 elements beside many of 14-17), and on CPU the biLSTM, the element FC and its
tanh cost in proportion to the rows they read. So QWeb works on the K real elements only
("packed": observation by observation, each in tree order), the biLSTM runs on a few buckets
of trees of similar length instead of one padded block, and the shallow heads read the
non-zero shallow features as lists. Everything here depends on the batch alone, so the online
and target networks share it (``QWeb.prepare``); the index work runs in numpy, whose calls on
arrays this small cost a fraction of torch's.

Shapes: B batch, N elements (padded), K real elements, F fields, T tokens, S shallow features.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from agent.encoding import N_SHALLOW, ObsBatch

LSTM_CALL_COST = 200
"""What one LSTM call costs beyond its rows, in row-steps (a row read for one step): measured on
2 cores, one call of the oneDNN LSTM costs about 0.2-0.3 ms before its first row and about 1.3 us
per row-step."""


@dataclass
class LSTMRun:
    """One one-way LSTM over a batch's sequences, in buckets of similar length.

    Sequence j reads packed rows ``start[j] + step * t`` for ``t < steps[j]`` (``step`` -1: a tree
    read from its last element). The inputs of all buckets are one (R, I) tensor, bucket after
    bucket, each time-major ((T_g, b_g, I) once reshaped); a slot past its sequence's end reads
    row K, a zero row, and since padding only ever follows a sequence no output reads it. Bucket
    shapes are rounded up (``_round_up``), the extra columns reading padding only.

    Attributes:
        index: (R,) packed element read at each slot (K: padding).
        out: (K,) slot of each element's output, or (S,) of each sequence's last output (R: a
            sequence of no steps, whose output is a zero row).
        shapes: (T_g, b_g) of each bucket.
    """

    index: torch.Tensor
    out: torch.Tensor
    shapes: list[tuple[int, int]]


@dataclass
class LSTMPlan:
    """The biLSTM over every tree (section 4.1, "Encoding DOM Trees"), and what the trees' layout is.

    Attributes:
        forward: each tree in document order, every element's output.
        backward: each tree reversed within its own length, every element's output.
        starts: (B,) packed index of each tree's first element (host memory).
        lengths: (B,) elements of each tree (host memory).
    """

    forward: LSTMRun
    backward: LSTMRun
    starts: np.ndarray
    lengths: np.ndarray

    def at(self, elements: np.ndarray, device: torch.device) -> tuple[LSTMRun, LSTMRun]:
        """Runs giving the outputs at one element of each tree, ``elements`` (B,), in tree order.

        The forward LSTM's output there reads the tree up to it, the backward one's the tree
        from its end back to it: together about half the steps of the whole biLSTM.
        """
        k, last = int(self.lengths.sum()), self.starts + self.lengths - 1
        inside = elements < self.lengths  # an element past its tree's end gets zero outputs
        forward = lstm_run(self.starts, np.where(inside, elements + 1, 0), 1, k, device)
        backward = lstm_run(last, np.where(inside, self.lengths - elements, 0), -1, k, device)
        return forward, backward


@dataclass
class ShallowEntries:
    """The batch's non-zero shallow features as lists, and the sibling groups of its elements.

    The shallow heads are linear in the features before their tanh, so they are evaluated from
    these entries (``QWeb._shallow_linear``): about a thousand per batch, against K x 2S = 200,000
    numbers in the dense (element, [own, sibling mean]) matrix.

    Attributes:
        element: (E,) packed element of each entry.
        field: (E,) its field, within its observation.
        feature: (E,) its index into the S features.
        value: (E,) float its value.
        entry_group: (E,) sibling group of its element.
        group: (K,) sibling group of each element: its parent's, or one of its own (K + i) for a root.
        inv_sib: (K,) float 1 / the element's siblings (1 for none).
    """

    element: torch.Tensor
    field: torch.Tensor
    feature: torch.Tensor
    value: torch.Tensor
    entry_group: torch.Tensor
    group: torch.Tensor
    inv_sib: torch.Tensor


@dataclass
class BatchInputs:
    """What the network derives from a batch without its weights (``QWeb.prepare``).

    Networks of one config (online and target) can share it for the same batch, and ``forward``
    computes it itself when not given. Words are looked up in one embedding call (one dense
    gradient of the table instead of four): the non-padding field tokens (Kf), then the
    non-padding element tokens (Ke), then the overlap words (M).

    Attributes:
        rows: (K,) flat padded index ``b * N + i`` of each element, in packed order.
        packed_of: (B * N,) packed index of each padded slot (0 for padding).
        row_batch: (K,) observation b of each element.
        word_ids: (Kf + Ke + M,) token ids to look up.
        field_rows: (Kf,) flat index ``b * 2F + j`` of each field token's key (j < F) or value (j >= F).
        field_weights: (Kf,) its weight: 1 / the key's (or value's) non-padding tokens.
        element_rows: (Ke,) packed element of each element token.
        element_weights: (Ke,) its weight: 1 / its attribute's tokens / the element's non-empty attributes.
        overlap_rows: (M,) packed element of each overlap word.
        element_flags: (K, flags) float state flags.
        value_held: (K, 1) float, the element holds some field's value (``value_match``), or None.
        field_valid: (K, F) float, the element's observation has this field.
        holds: (K, F) float, the element holds that field's value (``value_match``), or None.
        lstm: the bucketed biLSTM plan.
        shallow: the shallow entries and sibling groups, or None.
        shallow_field: (B, F, 2S) shallow field features with sibling means, or None (also with
            ``shallow_pairs``, whose field head reads the entries).
    """

    rows: torch.Tensor
    packed_of: torch.Tensor
    row_batch: torch.Tensor
    word_ids: torch.Tensor
    field_rows: torch.Tensor
    field_weights: torch.Tensor
    element_rows: torch.Tensor
    element_weights: torch.Tensor
    overlap_rows: torch.Tensor
    element_flags: torch.Tensor
    value_held: torch.Tensor | None
    field_valid: torch.Tensor
    holds: torch.Tensor | None
    lstm: LSTMPlan
    shallow: ShallowEntries | None
    shallow_field: torch.Tensor | None


def lstm_buckets(lengths: list[int], call_cost: int = LSTM_CALL_COST) -> list[int]:
    """Split lengths sorted longest first into buckets of least total cost; returns each bucket's end.

    A bucket of the sorted trees ``[i, j)`` costs ``(j - i) * lengths[i]`` row-steps plus
    ``call_cost``; the split is exact (dynamic programming over the distinct lengths).
    """
    # Bucket ends worth considering: after the last tree of each distinct length.
    ends = [j for j in range(1, len(lengths) + 1) if j == len(lengths) or lengths[j] != lengths[j - 1]]
    starts = [0, *ends[:-1]]
    best = [0] * (len(ends) + 1)  # best[g]: cost of the trees before starts[g] (g = len(ends): all)
    cut = [0] * (len(ends) + 1)
    for h in range(1, len(ends) + 1):
        best[h], cut[h] = min((best[g] + (ends[h - 1] - starts[g]) * lengths[starts[g]] + call_cost, g)
                              for g in range(h))
    out, h = [], len(ends)
    while h:
        out.append(ends[h - 1])
        h = cut[h]
    return out[::-1]


def _round_up(v: int) -> int:
    """``v`` rounded up to one of four values per octave (exact up to 8; 9 -> 10, 17 -> 20, 33 -> 40).

    oneDNN builds a primitive per LSTM shape and keeps 1024 of them: exact bucket shapes came to
    389 a thousand batches of book-flight-form in, and a miss costs about as much as the call.
    Rounded (padding columns and steps read the zero row), 94, for 7% more row-steps.
    """
    if v <= 8:
        return v
    step = 1 << (v.bit_length() - 3)
    return -(-v // step) * step


def lstm_run(start: np.ndarray, steps: np.ndarray, step: int, k: int, device: torch.device,
             every: bool = False) -> LSTMRun:
    """The bucketed layout of sequences ``start`` (S,) + ``step`` * t, t < ``steps`` (S,), over K rows (see ``LSTMRun``).

    With ``every``, each of the K elements is read exactly once and ``out`` gives every
    element's output; otherwise each sequence's last output.
    """
    order = np.argsort(-steps, kind="stable")  # longest first
    order = order[steps[order] > 0]
    sorted_steps = steps[order].tolist()
    base, column, width = np.zeros_like(steps), np.zeros_like(steps), np.ones_like(steps)
    shapes, first, offset = [], 0, 0
    for end in (lstm_buckets(sorted_steps) if sorted_steps else []):
        members = order[first:end]
        shape = (_round_up(sorted_steps[first]), _round_up(end - first))
        base[members], column[members], width[members] = offset, np.arange(end - first), shape[1]
        shapes.append(shape)
        offset += shape[0] * shape[1]
        first = end
    seq = np.repeat(np.arange(steps.size), steps)  # (total,) sequence of each read
    t = np.arange(seq.size) - (np.cumsum(steps) - steps)[seq]  # its step
    slot = base[seq] + t * width[seq] + column[seq]
    read = start[seq] + step * t  # packed element read
    index = np.full(offset, k)
    index[slot] = read
    if every:
        out = np.empty(k, dtype=np.int64)
        out[read] = slot
    else:
        out = np.where(steps > 0, base + (steps - 1) * width + column, offset)
    as_tensor = lambda a: torch.from_numpy(a.astype(np.int64)).to(device)  # noqa: E731
    return LSTMRun(index=as_tensor(index), out=as_tensor(out), shapes=shapes)


def lstm_plan(lengths: np.ndarray, device: torch.device) -> LSTMPlan:
    """The biLSTM over trees of ``lengths`` (B,), every element's output (see ``LSTMPlan``)."""
    k = int(lengths.sum())
    starts = np.cumsum(lengths) - lengths
    return LSTMPlan(forward=lstm_run(starts, lengths, 1, k, device, every=True),
                    backward=lstm_run(starts + lengths - 1, lengths, -1, k, device, every=True),
                    starts=starts, lengths=lengths)


def _np(t: torch.Tensor) -> np.ndarray:
    """A tensor's values as a numpy array (a view on CPU)."""
    return t.detach().cpu().numpy()


def shallow_entries(batch: ObsBatch, packed_of: np.ndarray, parent: np.ndarray,
                    pairs: bool = False) -> tuple[dict[str, np.ndarray], np.ndarray | None]:
    """The shallow entries and sibling groups (``ShallowEntries``'s fields), and the field features (B, F, 2S).

    Section 4.1: each (element, field) pair's features, with their mean over the element's
    siblings appended; summed over elements for the field head (equation 3), which is small and
    dense. None with ``pairs`` (its field head reads each pair from the entries).

    Args:
        batch: the batch.
        packed_of: (B * N,) packed element of each padded slot.
        parent: (K,) packed element of each element's parent, -1 for none.
        pairs: per element and field (``shallow_pairs``).
    """
    nf, s, k = batch.field_valid.shape[1], N_SHALLOW, parent.size
    cell = packed_of[_np(batch.shallow_element)]  # (E,) packed element of each entry
    feature, value = _np(batch.shallow_feature), _np(batch.shallow_value)
    # Sibling groups: the parent, or a group of its own (K + i) for a root.
    group = np.where(parent >= 0, parent, np.arange(k, 2 * k))  # (K,) in [0, 2K)
    inv_sib = 1.0 / np.maximum(np.bincount(group, minlength=2 * k)[group] - 1.0, 1.0)  # (K,) 1 / siblings
    entries = {"element": cell, "field": _np(batch.shallow_field) % nf, "feature": feature, "value": value,
               "entry_group": group[cell], "group": group, "inv_sib": inv_sib.astype(np.float32)}
    if pairs:
        return entries, None
    # Summed over elements, element i's features enter every sibling j's mean with weight
    # inv_sib[j]: coefficient sum_{j in group(i)} inv_sib[j] - inv_sib[i].
    coef = np.bincount(group, inv_sib, 2 * k)[group] - inv_sib  # (K,)
    b, at = batch.batch_size, _np(batch.shallow_field) * s + feature
    field_own = np.bincount(at, value, b * nf * s).reshape(b, nf, s)
    field_sib = np.bincount(at, value * coef[cell], b * nf * s).reshape(b, nf, s)
    return entries, np.concatenate([field_own, field_sib], -1).astype(np.float32)  # (B, F, 2S)


def _word_lists(batch: ObsBatch, rows: np.ndarray) -> dict[str, np.ndarray]:
    """``BatchInputs``' word fields: which tokens to look up, where each goes and with what weight."""
    b, nf = batch.field_valid.shape
    # Field words: keys then values, mean over each one's non-padding tokens.
    field_tokens = np.concatenate([_np(batch.key_tokens), _np(batch.value_tokens)], 1).reshape(b * 2 * nf, -1)
    f_nz = field_tokens != 0  # (B * 2F, T)
    f_flat = np.flatnonzero(f_nz)  # (Kf,) flat token index
    f_row = f_flat // field_tokens.shape[1]
    field_weight = np.float32(1.0) / np.maximum(f_nz.sum(1), 1).astype(np.float32)  # (B * 2F,)
    # Element words: mean over an attribute's tokens, then over the non-empty attributes.
    # Only the non-padding tokens (most attributes are empty): far cheaper backward.
    _, n, n_attrs, n_tok = batch.element_tokens.shape
    tokens = _np(batch.element_tokens).reshape(b * n, -1)[rows]  # (K, A * T)
    e_nz = tokens != 0
    per_attr = e_nz.reshape(rows.size, n_attrs, n_tok).sum(-1)  # (K, A) tokens of each attribute
    attr_weight = np.float32(1.0) / np.maximum(per_attr * (per_attr > 0).sum(-1, keepdims=True), 1).astype(np.float32)
    e_flat = np.flatnonzero(e_nz)  # (Ke,) flat token index
    word_ids = np.concatenate([field_tokens.reshape(-1)[f_flat], tokens.reshape(-1)[e_flat], _np(batch.overlap_token)])
    return {"word_ids": word_ids.astype(np.int64), "field_rows": f_row, "field_weights": field_weight[f_row],
            "element_rows": e_flat // (n_attrs * n_tok), "element_weights": attr_weight.reshape(-1)[e_flat // n_tok]}


def prepare_batch(batch: ObsBatch, shallow: bool, shallow_pairs: bool, value_match: bool) -> BatchInputs:
    """Everything ``QWeb.forward`` needs from ``batch`` that does not depend on its weights."""
    b, n = batch.element_valid.shape
    nf = batch.field_valid.shape[1]
    dev = batch.element_tokens.device
    valid = _np(batch.element_valid)  # (B, N)
    rows = np.flatnonzero(valid)  # (K,) flat padded index of each element
    row_batch = rows // n
    packed_of = np.zeros(b * n, dtype=np.int64)
    packed_of[rows] = np.arange(rows.size)
    value_field = _np(batch.value_field).reshape(-1)[rows]  # (K,)
    held = holds = entries = sh_f = None
    if value_match:
        held = (value_field >= 0).astype(np.float32)[:, None]  # (K, 1)
        holds = (value_field[:, None] == np.arange(nf)).astype(np.float32)  # (K, F)
    if shallow:
        parent = _np(batch.parent).reshape(-1)[rows]  # (K,) index within the tree
        parent = np.where(parent >= 0, packed_of[row_batch * n + np.maximum(parent, 0)], -1)
        entries, sh_f = shallow_entries(batch, packed_of, parent, shallow_pairs)

    def to(a: np.ndarray | None) -> torch.Tensor | None:
        return None if a is None else torch.from_numpy(np.ascontiguousarray(a)).to(dev)

    packed_rows = to(rows)
    return BatchInputs(
        rows=packed_rows, packed_of=to(packed_of), row_batch=to(row_batch),
        **{name: to(a) for name, a in _word_lists(batch, rows).items()},
        overlap_rows=to(packed_of[_np(batch.overlap_element)]),
        element_flags=batch.element_flags.reshape(b * n, -1).index_select(0, packed_rows), value_held=to(held),
        field_valid=to(_np(batch.field_valid).astype(np.float32)[row_batch]), holds=to(holds),
        lstm=lstm_plan(valid.sum(1), dev), shallow_field=to(sh_f),
        shallow=None if entries is None else ShallowEntries(**{name: to(a) for name, a in entries.items()}),
    )
