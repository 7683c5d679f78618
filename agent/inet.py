"""INET, the instructor network of MetaQWeb (paper section 5.1, Figure 2b).

INET reads a goal DOM tree and one instruction key and gives Q values for the composite
instruction action "copy attribute a of element e as the key's value":

- the DOM tree is encoded with QWeb's own encoder (word embeddings, key-element overlap
  embeddings, flags, biLSTM over the linearised tree: ``QWeb.encode_elements``), the key as
  QWeb encodes an instruction field whose value is empty (``QWeb.encode_fields``);
- Q(s, a_D) = the learned similarity <E(e), W k> of element and key encodings;
- softmax over that similarity pools the element encodings into one tree encoding; the
  context [tree encoding, key encoding] goes through an FC + tanh into scores over the
  attributes, Q(s, a_K);
- the composite Q(s, (e, a)) = Q(s, a_D = e) + Q(s, a_K = a).

Shapes: B batch, N elements, A attributes (``ATTRIBUTES``), h hidden_dim.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from agent.encoding import ATTRIBUTES, EncodedObs, ObsBatch, encode_observation
from agent.qweb import QWeb, QWebConfig
from agent.vocab import Vocabulary

N_ATTRIBUTES = len(ATTRIBUTES)


@dataclass(frozen=True)
class INETConfig:
    """Hyper-parameters of INET and of its observation encoding."""

    vocab_size: int = 20000
    """Rows of the word-embedding table; the Vocabulary's max_size must not exceed it."""
    embedding_dim: int = 32
    """Size of the learned word embeddings (no pretrained vectors)."""
    hidden_dim: int = 64
    """Size of key and element encodings (the biLSTM has hidden_dim // 2 per direction)."""
    attr_tokens: int = 6
    """Tokens kept per element attribute."""
    key_tokens: int = 8
    """Tokens kept per instruction key."""

    def encoder_config(self) -> QWebConfig:
        """The QWeb config whose encoder INET borrows (one field: the key; no value-match flag)."""
        return QWebConfig(
            vocab_size=self.vocab_size, embedding_dim=self.embedding_dim, hidden_dim=self.hidden_dim,
            shallow=False, max_fields=1, attr_tokens=self.attr_tokens, field_tokens=self.key_tokens,
            value_match=False,
        )


@dataclass
class INETOutput:
    """Q values of the instruction actions and which are allowed.

    Attributes:
        q_element: (B, N) Q(s, a_D).
        q_attribute: (B, A) Q(s, a_K).
        element_mask: (B, N) bool, a real element with at least one non-empty attribute.
        attribute_mask: (B, N, A) bool, attribute a of element e is non-empty.
    """

    q_element: torch.Tensor
    q_attribute: torch.Tensor
    element_mask: torch.Tensor
    attribute_mask: torch.Tensor

    def composite(self) -> torch.Tensor:
        """Q(s, (e, a)) = Q(s, a_D) + Q(s, a_K) for every pair -> (B, N, A), unmasked."""
        return self.q_element[:, :, None] + self.q_attribute[:, None, :]


def encode_instruction_state(elements: tuple[dict, ...] | list[dict], key: str, vocab: Vocabulary,
                             config: INETConfig, grow: bool = True) -> EncodedObs:
    """Encode an instruction state (goal tree, key) with QWeb's encoding, the key as a value-less field."""
    obs = {"fields": ({"key": key, "value": ""},), "elements": tuple(elements)}
    return encode_observation(obs, vocab, config.encoder_config(), grow=grow)


class INET(nn.Module):
    """The instructor deep Q network (section 5.1).

    Args:
        config: the hyper-parameters.
    """

    def __init__(self, config: INETConfig) -> None:
        super().__init__()
        self.config = config
        h = config.hidden_dim
        # QWeb's embeddings, key (field) encoder and DOM tree encoder; its Q heads stay unused.
        self.encoder = QWeb(config.encoder_config())
        self.element_key = nn.Linear(h, h)  # W in Q(s, a_D) = <E(e), W k>
        self.attribute_fc = nn.Sequential(nn.Linear(2 * h, h), nn.Tanh(), nn.Linear(h, N_ATTRIBUTES))

    def forward(self, batch: ObsBatch) -> INETOutput:
        """Q values for every (element, attribute) of every state in ``batch``."""
        key = self.encoder.encode_fields(batch)  # (B, 1, h)
        elements = self.encoder.encode_elements(batch, key)  # (B, N, h)
        key = key[:, 0]  # (B, h)
        q_element = torch.einsum("bnh,bh->bn", elements, self.element_key(key))  # (B, N)
        attribute_mask = (batch.element_tokens != 0).any(-1) & batch.element_valid[:, :, None]  # (B, N, A)
        element_mask = attribute_mask.any(-1)  # (B, N)
        # Attention over elements by the same similarity, pooled into one tree encoding.
        p = torch.softmax(q_element.masked_fill(~element_mask, -1e9), -1)  # (B, N)
        tree = torch.einsum("bn,bnh->bh", p, elements)  # (B, h)
        q_attribute = self.attribute_fc(torch.cat([tree, key], -1))  # (B, A)
        return INETOutput(q_element, q_attribute, element_mask, attribute_mask)


def inet_composite_q(q: INETOutput, actions: torch.Tensor) -> torch.Tensor:
    """Q(s, (e, a)) of the taken actions (B, 2) rows (element, attribute) -> (B,)."""
    rows = torch.arange(actions.shape[0], device=actions.device)
    return q.q_element[rows, actions[:, 0]] + q.q_attribute[rows, actions[:, 1]]


def inet_actions(q: INETOutput, epsilon: float = 0.0, generator: torch.Generator | None = None) -> torch.Tensor:
    """Epsilon-greedy (element, attribute) rows (B, 2) over the allowed pairs.

    The greedy pair maximises the composite Q; with probability ``epsilon`` a row takes a
    uniformly random allowed pair instead. A state with nothing allowed gets (0, 0).
    """
    with torch.no_grad():
        b, n, a = q.attribute_mask.shape
        mask = q.attribute_mask.reshape(b, n * a).clone()  # (B, N * A)
        mask[~mask.any(1), 0] = True
        flat = q.composite().reshape(b, n * a).masked_fill(~mask, float("-inf"))
        choice = flat.argmax(1)  # (B,)
        if epsilon > 0.0:
            explore = torch.rand(b, generator=generator, device=flat.device) < epsilon
            uniform = torch.multinomial(mask.float(), 1, generator=generator).squeeze(1)
            choice = torch.where(explore, uniform, choice)
        return torch.stack([choice // a, choice % a], 1)


def max_inet_q(q: INETOutput) -> torch.Tensor:
    """The largest composite Q over allowed pairs -> (B,); 0 where none is allowed."""
    flat = q.composite().masked_fill(~q.attribute_mask, float("-inf")).flatten(1).amax(1)  # (B,)
    return torch.where(torch.isfinite(flat), flat, torch.zeros_like(flat))
