"""The QWeb deep Q network with optional shallow encodings (paper section 4.1, equations 1-3).

Shapes: B batch, N elements, F fields, A attributes, T tokens, d embedding_dim, h hidden_dim.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import torch
import torch.nn.functional as F
from torch import nn

from agent.encoding import N_FLAGS, N_SHALLOW, ObsBatch, flag_count


@dataclass(frozen=True)
class QWebConfig:
    """Hyper-parameters of QWeb and of the observation encoding."""

    vocab_size: int = 20000
    """Rows of the word-embedding table; the Vocabulary's max_size must not exceed it."""
    embedding_dim: int = 32
    """Size of the learned word embeddings (no pretrained vectors)."""
    hidden_dim: int = 64
    """Size of field and element encodings (the biLSTM has hidden_dim // 2 per direction)."""
    min_word_count: int = 1
    """Sightings before a word gets its own embedding (1: at once); rarer words stay <unk>."""
    shallow: bool = False
    """Add the shallow encodings and their gates (equations 2 and 3)."""
    max_fields: int = 8
    """Most instruction fields; the FCs over rows of M take this many inputs."""
    attr_tokens: int = 6
    """Tokens kept per element attribute (and per attribute overlap sequence)."""
    field_tokens: int = 8
    """Tokens kept per field key and per field value."""
    kind_from_element: bool = True
    """Q(s, a_C | a_D) also reads the element encoding (False: rows of M only, as in the paper)."""
    centered_heads: bool = False
    """Centre Q(s, a_C | a_D) and Q(s, a_T | a_D) over the allowed kinds / fields (False: raw heads, as in the paper)."""
    value_match: bool = False
    """Tell the net which field's value each element holds (False: overlap word embeddings only, as in the paper)."""
    value_match_within: bool = False
    """With value_match, an element also holds a field whose words run inside its longer value (a menu label)."""
    shallow_pairs: bool = False
    """With shallow, Q_shallow(s, a_T | a_D) per (element, field) pair (False: per field only, equation 3)."""
    acted_flag: bool = False
    """Each element also carries whether this episode's actions clicked or typed into it (False: the page only)."""
    shallow_context: int = 0
    """With shallow, Q_shallow(s, a_D) also reads this many ReLU units max-pooled over the other elements (0: off)."""

    def __post_init__(self) -> None:
        """Reject sizes the network cannot use, before anything is built.

        The upper bounds keep a config read from a checkpoint or typed on a command line from
        allocating without bound (a vocab_size of 1e13 would be petabytes of embedding table).
        """
        limits = {"vocab_size": (2, 1_000_000), "embedding_dim": (1, 1024), "hidden_dim": (2, 2048),
                  "min_word_count": (1, 1_000_000), "max_fields": (1, 64), "attr_tokens": (1, 64),
                  "field_tokens": (1, 64), "shallow_context": (0, 1024)}
        for name, (lo, hi) in limits.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
                raise ValueError(f"{name} must be an integer within [{lo}, {hi}], not {value!r}")
        if self.hidden_dim % 2:
            raise ValueError(f"hidden_dim must be even (two LSTM directions), not {self.hidden_dim}")
        if self.vocab_size * self.embedding_dim > 2**26:
            raise ValueError(f"vocab_size * embedding_dim must be at most {2**26} (a 256 MiB table), not "
                             f"{self.vocab_size} * {self.embedding_dim}")


@dataclass
class BatchInputs:
    """What the network derives from a batch without its weights.

    ``QWeb.prepare`` computes it; networks of one config (online and target) can share it for
    the same batch, and ``forward`` computes it itself when not given. Words are looked up in
    one embedding call (one dense gradient of the table instead of four): the non-padding
    field tokens (Kf), then the non-padding element tokens (K), then the overlap words (M).

    Attributes:
        word_ids: (Kf + K + M,) token ids to look up.
        field_rows: (Kf,) flat index ``b * 2F + j`` of each field token's key (j < F) or value (j >= F).
        field_weights: (Kf,) its weight: 1 / the key's (or value's) non-padding tokens.
        element_rows: (K,) flat element index ``b * N + i`` of each element token.
        element_weights: (K,) its weight: 1 / its attribute's tokens / the element's non-empty attributes.
        reverse: (B * N,) flat index reversing each tree within its own length, padding kept
            last; the permutation is its own inverse.
        shallow_element: (B, N, 2S) shallow element features with sibling means, or None.
        shallow_field: (B, F, 2S) shallow field features with sibling means ((B, N, F, 2S) per
            element and field with ``shallow_pairs``), or None.
    """

    word_ids: torch.Tensor
    field_rows: torch.Tensor
    field_weights: torch.Tensor
    element_rows: torch.Tensor
    element_weights: torch.Tensor
    reverse: torch.Tensor
    shallow_element: torch.Tensor | None
    shallow_field: torch.Tensor | None


class _Words(NamedTuple):
    """Word vectors of one batch from a single embedding lookup."""

    keys: torch.Tensor  # (B, F, d) mean embedding of each field key
    values: torch.Tensor  # (B, F, d) mean embedding of each field value
    elements: torch.Tensor  # (B, N, d) element embedding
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
        # The biLSTM as two one-way LSTMs: padded batches run unpacked (packing is several times
        # slower on CPU) and the backward one reads each tree reversed within its own length.
        # value_match: a random password is a word seen in one episode only (and <unk> at test
        # time), so the embedding of its overlap is noise and a filled box looks like an empty
        # one. One "holds a field's value" flag into the biLSTM and one learned weight on the
        # matching entry of M give that fact a word-independent signal.
        # acted_flag: the network sees only the current page, so on click-tab "Tab 2 is shown"
        # reads the same whether Tab 1 was already searched or not; which elements this
        # episode's actions touched makes that state whole.
        n_in = 2 * d + flag_count(config) + int(config.value_match)
        self.lstm_forward = nn.LSTM(n_in, h // 2, batch_first=True)
        self.lstm_backward = nn.LSTM(n_in, h // 2, batch_first=True)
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
        """The weight-free part of the forward pass for ``batch`` (see ``BatchInputs``)."""
        b, n = batch.element_valid.shape
        dev = batch.element_tokens.device
        # Field words: keys then values, mean over each one's non-padding tokens.
        field_tokens = torch.cat([batch.key_tokens, batch.value_tokens], 1).flatten(0, 1)  # (B * 2F, T)
        f_row, f_col = (field_tokens != 0).nonzero(as_tuple=True)  # (Kf,) each
        f_count = (field_tokens != 0).sum(-1)  # (B * 2F,)
        # Element words: mean over an attribute's tokens, then over the non-empty attributes.
        # Only the non-padding tokens (most attributes are empty): far cheaper backward.
        tokens = batch.element_tokens  # (B, N, A, T)
        per_attr = (tokens != 0).sum(-1).reshape(b * n, -1)  # (B * N, A)
        n_attr = (per_attr > 0).sum(-1)  # (B * N,)
        flat = tokens.reshape(b * n, -1)  # (B * N, A * T)
        e_row, e_col = (flat != 0).nonzero(as_tuple=True)  # (K,) each
        e_weight = 1.0 / per_attr[e_row, e_col // tokens.shape[3]].float() / n_attr[e_row].float()
        lengths = batch.element_valid.sum(1, keepdim=True)  # (B, 1)
        pos = torch.arange(n, device=dev).expand(b, n)
        rev = torch.where(pos < lengths, lengths - 1 - pos, pos)  # (B, N)
        # A flat index_select: gather with an expanded index is several times slower on CPU.
        reverse = (rev + torch.arange(b, device=dev)[:, None] * n).reshape(-1)  # (B * N,)
        sh_el, sh_f = self._shallow_features(batch, self.config.shallow_pairs) if self.config.shallow else (None, None)
        return BatchInputs(
            word_ids=torch.cat([field_tokens[f_row, f_col], flat[e_row, e_col], batch.overlap_token]),
            field_rows=f_row, field_weights=1.0 / f_count[f_row].float(),
            element_rows=e_row, element_weights=e_weight,
            reverse=reverse, shallow_element=sh_el, shallow_field=sh_f,
        )

    def _words(self, batch: ObsBatch, inputs: BatchInputs) -> _Words:
        """Every word vector the batch needs, from one lookup in the embedding table."""
        b, n = batch.element_valid.shape
        nf, d = batch.field_valid.shape[1], self.config.embedding_dim
        kf, k = inputs.field_rows.numel(), inputs.element_rows.numel()
        vectors = F.embedding(inputs.word_ids, self.embedding.weight)  # (Kf + K + M, d)
        field_words, element_words, overlap = vectors.split([kf, k, vectors.shape[0] - kf - k])
        fields = vectors.new_zeros(b * 2 * nf, d).index_add(
            0, inputs.field_rows, field_words * inputs.field_weights[:, None]).reshape(b, 2 * nf, d)
        elements = vectors.new_zeros(b * n, d).index_add(
            0, inputs.element_rows, element_words * inputs.element_weights[:, None]).reshape(b, n, d)
        return _Words(keys=fields[:, :nf], values=fields[:, nf:], elements=elements, overlap=overlap)

    def encode_fields(self, batch: ObsBatch, inputs: BatchInputs | None = None, words: _Words | None = None) -> torch.Tensor:
        """E^f(i) = ReLU(FC([E_K(i), E_V(i)])) -> (B, F, h)."""
        if words is None:
            words = self._words(batch, self.prepare(batch) if inputs is None else inputs)
        return F.relu(self.field_fc(torch.cat([words.keys, words.values], -1)))  # (B, F, h)

    def encode_elements(self, batch: ObsBatch, fields: torch.Tensor, inputs: BatchInputs | None = None,
                        words: _Words | None = None) -> torch.Tensor:
        """DOM tree encoding: [E_C, element embedding, flags] -> biLSTM -> FC + tanh -> (B, N, h)."""
        inputs = self.prepare(batch) if inputs is None else inputs
        words = self._words(batch, inputs) if words is None else words
        b, n = batch.element_valid.shape
        # Conditional encoding E_C(i) = sum_f p_f E(f, D(i)) with E(f, D(i)) the overlap words'
        # embeddings averaged per attribute, then over attributes (weights precomputed).
        logits = fields @ self.field_attention  # (B, F)
        logits = logits.masked_fill(~batch.field_valid, -1e9)
        p = torch.softmax(logits, -1).reshape(-1)  # (B * F,)
        coef = batch.overlap_weight * p[batch.overlap_field]  # (M,)
        overlap = words.overlap * coef[:, None]  # (M, d)
        cond = overlap.new_zeros(b * n, overlap.shape[1]).index_add(0, batch.overlap_element, overlap)
        cond = cond.reshape(b, n, -1)  # (B, N, d)

        parts = [cond, words.elements, batch.element_flags[..., :N_FLAGS]]
        if self.config.value_match:
            parts.append((batch.value_field >= 0).float()[..., None])  # (B, N, 1)
        if self.config.acted_flag:  # last, so --init-from a run without it only appends an input
            parts.append(batch.element_flags[..., N_FLAGS:])  # (B, N, 1)
        x = torch.cat(parts, -1)  # (B, N, 2d + flags [+ 1])
        # Linearised tree in document pre-order (section 4.1, "Encoding DOM Trees").
        fwd, _ = self.lstm_forward(x)  # (B, N, h / 2); padding comes last, so never read
        x_rev = x.reshape(b * n, -1).index_select(0, inputs.reverse).reshape(b, n, -1)
        bwd, _ = self.lstm_backward(x_rev)  # (B, N, h / 2), in reversed order
        bwd = bwd.reshape(b * n, -1).index_select(0, inputs.reverse).reshape(b, n, -1)
        out = torch.cat([fwd, bwd], -1)  # (B, N, h)
        return torch.tanh(self.element_fc(out))  # (B, N, h)

    def shallow_q(self, batch: ObsBatch, inputs: BatchInputs | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Shallow Q values (section 4.1, "Incorporating Shallow Encodings").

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
        if inputs is None or inputs.shallow_element is None:
            element_vec, field_vec = self._shallow_features(batch, self.config.shallow_pairs)
        else:
            element_vec, field_vec = inputs.shallow_element, inputs.shallow_field
        if self.config.shallow_context:
            element_vec = torch.cat([element_vec, self._others_max(element_vec, batch.element_valid),
                                     batch.element_flags], -1)  # (B, N, 2S + k + flags)
        q_el = torch.tanh(self.shallow_element_fc(element_vec)).squeeze(-1)  # (B, N)
        q_f = torch.tanh(self.shallow_field_fc(field_vec)).squeeze(-1)  # (B, F)
        return q_el * self.shallow_element_scale, q_f * self.shallow_field_scale

    def _others_max(self, element_vec: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        """Per element and context unit, the largest value any other valid element has -> (B, N, k).

        The units are ReLUs, so 0 stands for padding and for an element with no others.
        """
        z = F.relu(self.shallow_context_fc(element_vec)) * valid[..., None].to(element_vec.dtype)  # (B, N, k)
        n = z.shape[1]
        if n < 2:
            return torch.zeros_like(z)
        top = z.topk(2, dim=1)  # values and indices (B, 2, k)
        first, second = top.values[:, :1], top.values[:, 1:2]  # (B, 1, k) each
        is_top = torch.arange(n, device=z.device)[None, :, None] == top.indices[:, :1]  # (B, N, k)
        return torch.where(is_top, second, first)

    @staticmethod
    def _shallow_features(batch: ObsBatch, pairs: bool = False) -> tuple[torch.Tensor, torch.Tensor]:
        """The shallow features summed over fields (B, N, 2S) and over elements (B, F, 2S), siblings appended.

        With ``pairs`` the second is per element and field, (B, N, F, 2S): the pair's own features
        and their mean over the element's siblings.
        """
        s = batch.shallow  # (B, N, F, S)
        b, n = batch.element_valid.shape
        own = torch.arange(n, device=s.device).expand(b, n)
        group = torch.where(batch.parent >= 0, batch.parent, n + own)  # (B, N) sibling group
        count = s.new_zeros(b, 2 * n).scatter_add(1, group, batch.element_valid.float())
        inv_sib = 1.0 / (count.gather(1, group) - 1.0).clamp(min=1.0)  # (B, N) 1 / siblings
        # Sibling means are linear in s, so both sums are taken on the small reduced tensors.
        per_element = s.sum(2)  # (B, N, S): own features summed over fields
        flat_group = (group + torch.arange(b, device=s.device)[:, None] * 2 * n).reshape(-1)  # (B * N,)
        total = per_element.new_zeros(b * 2 * n, s.shape[3]).index_add(0, flat_group, per_element.reshape(b * n, -1))
        sib_element = (total.index_select(0, flat_group).reshape(b, n, -1) - per_element) * inv_sib[:, :, None]
        element_vec = torch.cat([per_element, sib_element], -1)  # (B, N, 2S)
        if pairs:
            flat = s.reshape(b * n, -1)  # (B * N, F * S)
            pair_total = flat.new_zeros(b * 2 * n, flat.shape[1]).index_add(0, flat_group, flat)
            sib_pair = (pair_total.index_select(0, flat_group) - flat).reshape(s.shape) * inv_sib[:, :, None, None]
            return element_vec, torch.cat([s, sib_pair], -1)  # (B, N, F, 2S)
        # Summed over elements, element i's features enter every sibling j's mean with weight
        # inv_sib[j]: coefficient sum_{j in group(i)} inv_sib[j] - inv_sib[i].
        group_inv = inv_sib.new_zeros(b, 2 * n).scatter_add(1, group, inv_sib)
        coef = group_inv.gather(1, group) - inv_sib  # (B, N)
        sib_field = torch.einsum("bn,bnfs->bfs", coef, s)  # (B, F, S)
        field_vec = torch.cat([s.sum(1), sib_field], -1)  # (B, F, 2S)
        return element_vec, field_vec

    def forward(self, batch: ObsBatch, inputs: BatchInputs | None = None) -> QOutput:
        """Q values for every atomic action of every observation in ``batch``.

        Args:
            batch: a collated batch.
            inputs: ``self.prepare(batch)``, when already computed (by a network of the same config).
        """
        mf = self.config.max_fields
        nf = batch.field_valid.shape[1]
        if nf > mf:
            raise ValueError(f"batch has {nf} fields > config.max_fields {mf}")
        inputs = self.prepare(batch) if inputs is None else inputs
        words = self._words(batch, inputs)
        fields = self.encode_fields(batch, words=words)  # (B, F, h)
        elements = self.encode_elements(batch, fields, inputs, words)  # (B, N, h)
        fv = batch.field_valid.float()  # (B, F)
        # Context matrix M: pairwise similarity of element and field encodings.
        m = torch.einsum("bnh,bfh->bnf", elements, fields)  # (B, N, F)
        if self.config.value_match:
            holds = F.one_hot(batch.value_field.clamp(min=-1) + 1, nf + 1)[..., 1:]  # (B, N, F)
            m = m + self.value_match_weight * holds.to(m.dtype)
        m = m * fv[:, None, :]
        rows = F.pad(m, (0, mf - nf))  # (B, N, max_fields)
        q_element = (self.element_q_fc(rows)[..., :nf] * fv[:, None, :]).sum(-1)  # (B, N)
        kind_in = torch.cat([rows, elements], -1) if self.config.kind_from_element else rows
        q_kind = self.kind_q_fc(kind_in)  # (B, N, 2)
        q_field = m  # (B, N, F): Q(s, a_T | a_D) = M
        if self.config.shallow:
            sh_el, sh_f = self.shallow_q(batch, inputs)  # (B, N), (B, F)
            gu, gv = torch.sigmoid(self.gate_u), torch.sigmoid(self.gate_v)
            q_element = q_element * (1 - gu) + sh_el * gu  # equation 2
            sh_f = sh_f if self.config.shallow_pairs else sh_f[:, None, :]  # (B, N, F) or (B, 1, F)
            q_field = q_field * (1 - gv) + sh_f * gv  # equation 3
        em = batch.element_mask & batch.element_valid  # (B, N)
        can_type = em & batch.type_mask & batch.field_valid.any(1, keepdim=True)
        kind_mask = torch.stack([em, can_type], -1)  # (B, N, 2)
        if self.config.centered_heads:
            # Equation 1 is a sum whose parts the TD loss never sees apart, so a constant can
            # drift between them: the field head of a rewarded typing action rose by ~1.2 for
            # every element and every untried "type field f into e" then looked worth 2 (the
            # return is at most 1). As advantages (dueling, Wang et al. 2016) the lower heads
            # only rank kinds and fields, and Q(s, a_D) carries the level.
            q_kind = q_kind - _masked_mean(q_kind, kind_mask)
            q_field = q_field - _masked_mean(q_field, batch.field_valid[:, None, :].expand_as(q_field))
        return QOutput(
            q_element=q_element, q_kind=q_kind, q_field=q_field, element_mask=em,
            kind_mask=kind_mask, field_mask=batch.field_valid,
        )
