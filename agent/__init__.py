"""The QWeb agent: observation encoding, the deep Q network and action selection.

See docs/agent-api.md for the contract with ``trainers/``.
"""

from agent.encoding import EncodedObs, ObsBatch, collate, encode_observation
from agent.policy import NoopMemory, best_composite_actions, composite_q, max_composite_q, page_key, select_actions
from agent.qweb import QOutput, QWeb, QWebConfig
from agent.vocab import Vocabulary, tokenize

__all__ = [
    "EncodedObs",
    "NoopMemory",
    "ObsBatch",
    "QOutput",
    "QWeb",
    "QWebConfig",
    "Vocabulary",
    "best_composite_actions",
    "collate",
    "composite_q",
    "encode_observation",
    "max_composite_q",
    "page_key",
    "select_actions",
    "tokenize",
]
