"""The QWeb deep Q network with optional shallow encodings (paper section 4.1, equations 1-3).

Shapes: B batch, N elements (padded), K real elements, F fields, A attributes, T tokens,
d embedding_dim, h hidden_dim. Inside, elements are packed (K rows, ``agent.packing``); the
Q values come out padded (B, N, ...), 0 on padding.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import torch
import torch.nn.functional as F
from torch import nn

from agent.config import QWebConfig
from agent.encoding import N_FLAGS, N_SHALLOW, ObsBatch, flag_count
from agent.packing import BatchInputs, LSTMRun, ShallowEntries, prepare_batch


class _Words(NamedTuple):
    """Word vectors of one batch from a single embedding lookup."""

    keys: torch.Tensor  # (B, F, d) mean embedding of each field key
    values: torch.Tensor  # (B, F, d) mean embedding of each field value
    elements: torch.Tensor  # (K, d) element embedding
    overlap: torch.Tensor  # (M, d) overlap word embeddings, unweighted


@dataclass
class QOutput:
    """Q values of the atomic actions (section 3) and which actions are allowed.

    The Q tensors are left unmasked (finite everywhere); the policy functions apply the masks.

    Attributes:
        q_element: (B, N) Q(s, a_D).
        q_kind: (B, N, 2) Q(s, a_C | a_D), 0 click, 1 type.
        q_field: (B, N, F) Q(s, a_T | a_D).
        element_mask: (B, N) bool, True = allowed.
        kind_mask: (B, N, 2) bool.
        field_mask: (B, F) bool.
    """

    q_element: torch.Tensor
    q_kind: torch.Tensor
    q_field: torch.Tensor
    element_mask: torch.Tensor
    kind_mask: torch.Tensor
    field_mask: torch.Tensor


def _masked_mean(values: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean of ``values`` (..., K) over the allowed entries of ``mask`` -> (..., 1); 0 where none is."""
    m = mask.to(values.dtype)
    return (values * m).sum(-1, keepdim=True) / m.sum(-1, keepdim=True).clamp(min=1.0)


class QWeb(nn.Module):
    """QWeb (section 4.1): instruction, DOM-instruction overlap and DOM tree encoders, Q heads.

    Args:
        config: the hyper-parameters.
    """

    def __init__(self, config: QWebConfig) -> None:
        super().__init__()
        self.config = config
        d, h, mf = config.embedding_dim, config.hidden_dim, config.max_fields
        self.embedding = nn.Embedding(config.vocab_size, d, padding_idx=0)
        nn.init.normal_(self.embedding.weight, std=0.3)
        with torch.no_grad():
            self.embedding.weight[0].zero_()
        self.field_fc = nn.Linear(2 * d, h)
        # u in p_f = softmax(u * E^f) (section 4.1, "Encoding DOM-Instruction Intersection").
        self.field_attention = nn.Parameter(torch.zeros(h))
        # The biLSTM as two one-way LSTMs over buckets of trees of similar length (PackedSequence
        # runs without oneDNN on CPU, several times slower); the backward one reads each tree
        # reversed within its own length.
        # value_match: a random password is a word seen in one episode only (and <unk> at test
        # time), so the embedding of its overlap is noise and a filled box looks like an empty
        # one. One "holds a field's value" flag into the biLSTM and one learned weight on the
        # matching entry of M give that fact a word-independent signal.
        # acted_flag: the network sees only the current page, so on click-tab "Tab 2 is shown"
        # reads the same whether Tab 1 was already searched or not; which elements this
        # episode's actions touched makes that state whole.
        n_in = 2 * d + flag_count(config) + int(config.value_match)
        # Time-major (no transposes); the state dict is the same either way.
        self.lstm_forward = nn.LSTM(n_in, h // 2)
        self.lstm_backward = nn.LSTM(n_in, h // 2)
        if config.value_match:
            self.value_match_weight = nn.Parameter(torch.zeros(()))
        self.element_fc = nn.Linear(h, h)
        self.element_q_fc = nn.Linear(mf, mf)
        # With one field a row of M is a single number, too little to tell a text box (type)
        # from a button (click); kind_from_element adds the element encoding to this FC.
        self.kind_q_fc = nn.Linear(mf + (h if config.kind_from_element else 0), 2)
        if config.shallow:
            k = config.shallow_context
            if k:
                # Equation 2 scores each element on its own, so "the last of the user's posts is
                # still unliked" cannot lower Submit's score; with it, Submit's Q rose with the
                # share of the goal done. The element head also reads, per unit, the most any
                # other element shows of it (a leave-one-out max), and the element's flags:
                # Submit's own shallow features are zero, as a text span's are.
                self.shallow_context_fc = nn.Linear(2 * N_SHALLOW, k)
            self.shallow_element_fc = nn.Linear(2 * N_SHALLOW + (k + flag_count(config) if k else 0), 1)
            self.shallow_field_fc = nn.Linear(2 * N_SHALLOW, 1)
            self.shallow_element_scale = nn.Parameter(torch.ones(()))
            self.shallow_field_scale = nn.Parameter(torch.ones(()))
            self.gate_u = nn.Parameter(torch.zeros(()))  # equation 2
            self.gate_v = nn.Parameter(torch.zeros(()))  # equation 3

    def prepare(self, batch: ObsBatch) -> BatchInputs:
        """The weight-free part of the forward pass for ``batch`` (see ``agent.packing.BatchInputs``)."""
        c = self.config
        return prepare_batch(batch, shallow=c.shallow, shallow_pairs=c.shallow_pairs, value_match=c.value_match)

    def _words(self, batch: ObsBatch, inputs: BatchInputs) -> _Words:
        """Every word vector the batch needs, from one lookup in the embedding table."""
        b, nf, d = batch.batch_size, batch.field_valid.shape[1], self.config.embedding_dim
        kf, ke, k = inputs.field_rows.numel(), inputs.element_rows.numel(), inputs.rows.numel()
        vectors = F.embedding(inputs.word_ids, self.embedding.weight)  # (Kf + Ke + M, d)
        field_words, element_words, overlap = vectors.split([kf, ke, vectors.shape[0] - kf - ke])
        fields = vectors.new_zeros(b * 2 * nf, d).index_add(
            0, inputs.field_rows, field_words * inputs.field_weights[:, None]).reshape(b, 2 * nf, d)
        elements = vectors.new_zeros(k, d).index_add(0, inputs.element_rows, element_words * inputs.element_weights[:, None])
        return _Words(keys=fields[:, :nf], values=fields[:, nf:], elements=elements, overlap=overlap)

    def encode_fields(self, batch: ObsBatch, inputs: BatchInputs | None = None, words: _Words | None = None) -> torch.Tensor:
        """E^f(i) = ReLU(FC([E_K(i), E_V(i)])) -> (B, F, h)."""
        if words is None:
            words = self._words(batch, self.prepare(batch) if inputs is None else inputs)
        return F.relu(self.field_fc(torch.cat([words.keys, words.values], -1)))  # (B, F, h)

    def encode_elements(self, batch: ObsBatch, fields: torch.Tensor, inputs: BatchInputs | None = None,
                        words: _Words | None = None) -> torch.Tensor:
        """DOM tree encoding: [E_C, element embedding, flags] -> biLSTM -> FC + tanh -> (B, N, h), 0 on padding."""
        inputs = self.prepare(batch) if inputs is None else inputs
        packed = self._encode_packed(batch, fields, inputs, words)  # (K, h)
        return _unpack(packed, inputs.rows, batch.element_valid.numel()).reshape(*batch.element_valid.shape, -1)

    def _encode_packed(self, batch: ObsBatch, fields: torch.Tensor, inputs: BatchInputs,
                       words: _Words | None = None, elements: torch.Tensor | None = None) -> torch.Tensor:
        """``encode_elements`` on the real elements only -> (K, h), or on element ``elements`` (B,) of each tree -> (B, h)."""
        words = self._words(batch, inputs) if words is None else words
        # Conditional encoding E_C(i) = sum_f p_f E(f, D(i)) with E(f, D(i)) the overlap words'
        # embeddings averaged per attribute, then over attributes (weights precomputed).
        logits = fields @ self.field_attention  # (B, F)
        logits = logits.masked_fill(~batch.field_valid, -1e9)
        p = torch.softmax(logits, -1).reshape(-1)  # (B * F,)
        coef = batch.overlap_weight * p[batch.overlap_field]  # (M,)
        overlap = words.overlap * coef[:, None]  # (M, d)
        cond = overlap.new_zeros(inputs.rows.numel(), overlap.shape[1]).index_add(0, inputs.overlap_rows, overlap)  # (K, d)

        parts = [cond, words.elements, inputs.element_flags[:, :N_FLAGS]]
        if self.config.value_match:
            parts.append(inputs.value_held)  # (K, 1)
        # Last, so --init-from a run without them appends.
        if flag_count(self.config) > N_FLAGS:
            parts.append(inputs.element_flags[:, N_FLAGS:])  # (K, the flags beyond N_FLAGS: acted, ranks, ...)
        x = torch.cat(parts, -1)  # (K, 2d + flags [+ 1])
        # Linearised tree in document pre-order (section 4.1, "Encoding DOM Trees").
        plan = inputs.lstm
        # One element per tree: each direction reads its tree only up to that element.
        runs = (plan.forward, plan.backward) if elements is None else plan.at(elements.cpu().numpy(), x.device)
        x = torch.cat([x, x.new_zeros(1, x.shape[1])])  # (K + 1, I): row K is what padding slots read
        fwd = self._run_lstm(self.lstm_forward, x, runs[0])  # (K or B, h / 2)
        bwd = self._run_lstm(self.lstm_backward, x, runs[1])
        return torch.tanh(self.element_fc(torch.cat([fwd, bwd], -1)))  # (K or B, h)

    @staticmethod
    def _run_lstm(lstm: nn.LSTM, x: torch.Tensor, run: LSTMRun) -> torch.Tensor:
        """One LSTM over the buckets of ``run``, reading rows of ``x`` (K + 1, I) -> (run.out.numel(), H)."""
        if not run.shapes:
            return x.new_zeros(run.out.numel(), lstm.hidden_size)
        slots = x.index_select(0, run.index)  # (R, I)
        sizes = [t * b for t, b in run.shapes]
        # The op nn.LSTM calls, called directly: the module's own checks cost ~70 us a call, and a
        # TD update makes 16 calls.
        params = [lstm.weight_ih_l0, lstm.weight_hh_l0, lstm.bias_ih_l0, lstm.bias_hh_l0]
        outs = []
        for chunk, (t, b) in zip(slots.split(sizes), run.shapes, strict=True):
            h0 = x.new_zeros(1, b, lstm.hidden_size)
            out, _, _ = torch.lstm(chunk.view(t, b, -1), (h0, h0), params, True, 1, 0.0, lstm.training, False, False)
            outs.append(out.view(t * b, -1))
        return torch.cat([*outs, x.new_zeros(1, lstm.hidden_size)]).index_select(0, run.out)

    def shallow_q(self, batch: ObsBatch, inputs: BatchInputs | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Shallow Q values (section 4.1, "Incorporating Shallow Encodings"), padded (0 on padding).

        The shallow matrix holds word-level similarities of each (element, field) pair, with the
        mean over the element's siblings appended. Summed over fields it gives an element vector,
        summed over elements a field vector; each goes through FC + tanh, times a trainable scale.
        With ``shallow_pairs`` the field head reads each (element, field) pair's own features
        instead, so which field goes into which box can be told apart: equation 3's field
        vector is the same for every element, and on book-flight-form its gate went to 0.99,
        so a warm-started policy typed the same field into every box.

        Returns:
            (B, N) Q_shallow(s, a_D) and (B, F) Q_shallow(s, a_T) ((B, N, F) with ``shallow_pairs``).
        """
        inputs = self.prepare(batch) if inputs is None or inputs.shallow is None else inputs
        q_el, q_f = self._shallow_q_packed(batch, inputs)  # (K,), (B, F) or (K, F)
        shape = batch.element_valid.shape
        q_el = _unpack(q_el, inputs.rows, batch.element_valid.numel()).reshape(shape)
        if self.config.shallow_pairs:
            q_f = _unpack(q_f, inputs.rows, batch.element_valid.numel()).reshape(*shape, -1)
        return q_el, q_f

    def _shallow_q_packed(self, batch: ObsBatch, inputs: BatchInputs) -> tuple[torch.Tensor, torch.Tensor]:
        """``shallow_q`` on the real elements: (K,) and (B, F) ((K, F) with ``shallow_pairs``)."""
        if inputs.shallow is None:  # prepared by a network without shallow encodings
            inputs = prepare_batch(batch, shallow=True, shallow_pairs=self.config.shallow_pairs, value_match=False)
        sh, k, fc = inputs.shallow, inputs.rows.numel(), self.shallow_element_fc
        if self.config.shallow_context:
            z = F.relu(_shallow_linear(self.shallow_context_fc.weight, sh, k) + self.shallow_context_fc.bias)  # (K, k)
            rest = torch.cat([self._others_max(z, batch, inputs), inputs.element_flags], -1)  # (K, k + flags)
            pre = _shallow_linear(fc.weight[:, :2 * N_SHALLOW], sh, k) + F.linear(rest, fc.weight[:, 2 * N_SHALLOW:],
                                                                                 fc.bias)
        else:
            pre = _shallow_linear(fc.weight, sh, k) + fc.bias  # (K, 1)
        q_el = torch.tanh(pre).squeeze(-1)  # (K,)
        if self.config.shallow_pairs:
            nf = batch.field_valid.shape[1]
            q_f = torch.tanh(_shallow_linear(self.shallow_field_fc.weight, sh, k, nf) + self.shallow_field_fc.bias)
        else:
            q_f = torch.tanh(self.shallow_field_fc(inputs.shallow_field))  # (B, F, 1)
        return q_el * self.shallow_element_scale, q_f.squeeze(-1) * self.shallow_field_scale

    def _others_max(self, z: torch.Tensor, batch: ObsBatch, inputs: BatchInputs) -> torch.Tensor:
        """Per element and context unit of ``z`` (K, k), the largest value any other element of its page has -> (K, k).

        The units are ReLUs, so 0 stands for padding and for an element with no others.
        """
        b, n = batch.element_valid.shape
        padded = _unpack(z, inputs.rows, b * n).reshape(b, n, -1)  # (B, N, k)
        if n < 2:
            return torch.zeros_like(z)
        top = padded.topk(2, dim=1)  # values and indices (B, 2, k)
        first, second = top.values[:, :1], top.values[:, 1:2]  # (B, 1, k) each
        is_top = torch.arange(n, device=z.device)[None, :, None] == top.indices[:, :1]  # (B, N, k)
        return torch.where(is_top, second, first).reshape(b * n, -1).index_select(0, inputs.rows)  # (K, k)

    def forward(self, batch: ObsBatch, inputs: BatchInputs | None = None,
                elements: torch.Tensor | None = None) -> QOutput:
        """Q values for every atomic action of every observation in ``batch``.

        Args:
            batch: a collated batch.
            inputs: ``self.prepare(batch)``, when already computed (by a network of the same config).
            elements: (B,) one element of each observation: only its Q values are computed, the
                other elements' entries are meaningless. A TD loss reads one element per
                observation: the heads and their backward then cost B rows instead of K, and each
                direction of the biLSTM reads its tree only up to that element.
        """
        mf = self.config.max_fields
        b, n = batch.element_valid.shape
        nf = batch.field_valid.shape[1]
        if nf > mf:
            raise ValueError(f"batch has {nf} fields > config.max_fields {mf}")
        inputs = self.prepare(batch) if inputs is None else inputs
        words = self._words(batch, inputs)
        fields = self.encode_fields(batch, words=words)  # (B, F, h)
        if elements is None:  # rows R: every element (K)
            at, flat = None, inputs.rows
        else:  # rows R: the given element of each observation (B)
            flat = torch.arange(b, device=elements.device) * n + elements
            at = inputs.packed_of.index_select(0, flat)
        enc = self._encode_packed(batch, fields, inputs, words, elements)  # (R, h)
        q_element, q_kind, q_field = self._heads(batch, inputs, fields, enc, at, flat)
        em = batch.element_mask & batch.element_valid  # (B, N)
        can_type = em & batch.type_mask & batch.field_valid.any(1, keepdim=True)
        kind_mask = torch.stack([em, can_type], -1)  # (B, N, 2)
        if self.config.centered_heads:
            # Equation 1 is a sum whose parts the TD loss never sees apart, so a constant can
            # drift between them: the field head of a rewarded typing action rose by ~1.2 for
            # every element and every untried "type field f into e" then looked worth 2 (the
            # return is at most 1). As advantages (dueling, Wang et al. 2016) the lower heads
            # only rank kinds and fields, and Q(s, a_D) carries the level.
            # Only where the instruction has a field: without one, M is empty and Q(s, a_D) is one
            # value for every element, so the kind head (which reads the element encoding) is all
            # that tells them apart, and centring it over a button's one kind (click) left every
            # button the same Q ("Click button ONE, then click button TWO.").
            has_fields = batch.field_valid.any(1)[:, None, None]  # (B, 1, 1)
            q_kind = torch.where(has_fields, q_kind - _masked_mean(q_kind, kind_mask), q_kind)
            q_field = q_field - _masked_mean(q_field, batch.field_valid[:, None, :].expand_as(q_field))
        return QOutput(
            q_element=q_element, q_kind=q_kind, q_field=q_field, element_mask=em,
            kind_mask=kind_mask, field_mask=batch.field_valid,
        )

    def _heads(self, batch: ObsBatch, inputs: BatchInputs, fields: torch.Tensor, enc: torch.Tensor,
               at: torch.Tensor | None, flat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The three Q heads (uncentred) of the R elements encoded in ``enc`` (R, h), padded.

        ``at`` (R,) is their packed index (None: R = K, every element) and ``flat`` (R,) their
        padded one. Returns (B, N) Q(s, a_D), (B, N, 2) Q(s, a_C | a_D), (B, N, F) Q(s, a_T | a_D).
        """
        mf, nf = self.config.max_fields, batch.field_valid.shape[1]
        b, n = batch.element_valid.shape

        def rows_of(t: torch.Tensor) -> torch.Tensor:
            return t if at is None else t.index_select(0, at)

        fv = rows_of(inputs.field_valid)  # (R, F)
        # Context matrix M: pairwise similarity of element and field encodings.
        own_fields = fields if at is not None else \
            fields.reshape(b, -1).index_select(0, inputs.row_batch).reshape(-1, nf, fields.shape[2])  # (R, F, h)
        # Multiply and sum rather than bmm: K batched (F, h) x (h, 1) products run several times slower.
        m = (own_fields * enc[:, None, :]).sum(-1)  # (R, F)
        if self.config.value_match:
            m = m + self.value_match_weight * rows_of(inputs.holds)
        m = m * fv
        padded_m = F.pad(m, (0, mf - nf))  # (R, max_fields)
        q_element = (self.element_q_fc(padded_m)[:, :nf] * fv).sum(-1)  # (R,)
        kind_in = torch.cat([padded_m, enc], -1) if self.config.kind_from_element else padded_m
        q_kind = self.kind_q_fc(kind_in)  # (R, 2)
        q_field = _unpack(m, flat, b * n).reshape(b, n, nf)  # (B, N, F): Q(s, a_T | a_D) = M
        if self.config.shallow:
            sh_el, sh_f = self._shallow_q_packed(batch, inputs)  # (K,), (B, F) or (K, F)
            gu, gv = torch.sigmoid(self.gate_u), torch.sigmoid(self.gate_v)
            q_element = q_element * (1 - gu) + rows_of(sh_el) * gu  # equation 2
            # Padded, as equation 3's field term is one vector per page (padding rows get it too).
            sh_f = _unpack(rows_of(sh_f), flat, b * n).reshape(b, n, nf) if self.config.shallow_pairs \
                else sh_f[:, None, :]
            q_field = q_field * (1 - gv) + sh_f * gv  # equation 3
        return _unpack(q_element, flat, b * n).reshape(b, n), _unpack(q_kind, flat, b * n).reshape(b, n, 2), q_field


def _shallow_linear(weight: torch.Tensor, sh: ShallowEntries, k: int, nf: int | None = None) -> torch.Tensor:
    """``weight`` (O, 2S) times each element's shallow vector [own, sibling mean] -> (K, O).

    With ``nf``, times each (element, field) pair's -> (K, F, O). The map is linear, so it is
    summed from the non-zero entries (about a thousand a batch) instead of made dense (K x 2S).
    """
    s = N_SHALLOW
    own_w = weight[:, :s].t().index_select(0, sh.feature) * sh.value[:, None]  # (E, O)
    sib_w = weight[:, s:2 * s].t().index_select(0, sh.feature) * sh.value[:, None]
    cell, group_cell, group, inv_sib = sh.element, sh.entry_group, sh.group, sh.inv_sib
    if nf is not None:  # cells are (element, field) pairs
        cell, group_cell = cell * nf + sh.field, group_cell * nf + sh.field
        group = (group[:, None] * nf + torch.arange(nf, device=group.device)).reshape(-1)  # (K * F,)
        inv_sib = inv_sib.repeat_interleave(nf)
    cells, out = group.numel(), weight.shape[0]
    own = own_w.new_zeros(cells, out).index_add(0, cell, own_w)  # (cells, O)
    own_sib = sib_w.new_zeros(cells, out).index_add(0, cell, sib_w)
    # Each group's sum of sibling terms, less the element's own: its siblings' sum.
    groups = sib_w.new_zeros(2 * cells, out).index_add(0, group_cell, sib_w)
    total = own + (groups.index_select(0, group) - own_sib) * inv_sib[:, None]
    return total if nf is None else total.reshape(k, nf, out)


def _unpack(packed: torch.Tensor, rows: torch.Tensor, size: int) -> torch.Tensor:
    """Packed rows (K, ...) back to ``size`` flat padded rows (size, ...), 0 on padding."""
    return packed.new_zeros(size, *packed.shape[1:]).index_copy(0, rows, packed)
