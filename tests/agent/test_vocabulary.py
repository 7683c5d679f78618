"""Vocabulary: tokenisation, unseen words, serialisation."""

from __future__ import annotations

import json

import pytest

from agent import Vocabulary, tokenize
from agent.vocab import PAD_ID, UNK_ID


@pytest.mark.parametrize(
    ("text", "tokens"),
    [
        ("Hello, World!", ["hello", "world"]),
        ("12/04/2026", ["12", "4", "2026"]),
        ("04", ["4"]),
        ("00 0", ["0", "0"]),
        ("flight2LA", ["flight", "2", "la"]),
        ("btn-primary_big", ["btn", "primary", "big"]),
        ("Zürich café", ["zürich", "café"]),
        ("", []),
        ("  --  ", []),
    ],
)
def test_tokenize(text: str, tokens: list[str]) -> None:
    assert tokenize(text) == tokens
    assert Vocabulary.tokenize(text) == tokens


def test_date_value_shares_token_with_calendar_cell() -> None:
    assert set(tokenize("12/04/2026")) & set(tokenize("4")) == {"4"}


def test_unseen_words_grow_then_unk() -> None:
    vocab = Vocabulary(max_size=4)
    assert vocab.ids(["a", "b", "a"], grow=True) == [2, 3, 2]
    assert vocab.full
    assert vocab.ids(["c"], grow=True) == [UNK_ID]  # full
    assert vocab.ids(["a", "zz"], grow=False) == [2, UNK_ID]
    assert len(vocab) == 4


def test_no_growth_without_grow_or_when_frozen() -> None:
    vocab = Vocabulary()
    assert vocab.ids(["new"], grow=False) == [UNK_ID]
    assert "new" not in vocab
    vocab.freeze()
    assert vocab.ids(["new"], grow=True) == [UNK_ID]
    assert len(vocab) == 2


def test_special_ids() -> None:
    vocab = Vocabulary()
    assert vocab.word(PAD_ID) == "<pad>" and vocab.word(UNK_ID) == "<unk>"


def test_round_trip_through_json() -> None:
    vocab = Vocabulary(max_size=100)
    ids = vocab.ids(tokenize("Book a flight from SFO to LA on 12/04"), grow=True)
    vocab.freeze()
    back = Vocabulary.from_dict(json.loads(json.dumps(vocab.to_dict())))
    assert back.to_dict() == vocab.to_dict()
    assert back.ids(tokenize("Book a flight from SFO to LA on 12/04"), grow=True) == ids
    assert back.frozen and back.max_size == 100


def test_from_dict_refuses_corrupt() -> None:
    with pytest.raises(ValueError):
        Vocabulary.from_dict({"max_size": 10, "words": ["a", "<pad>", "<unk>"]})
    with pytest.raises(ValueError):
        Vocabulary.from_dict({"max_size": 10, "words": ["<pad>", "<unk>", "a", "a"]})
    with pytest.raises(ValueError):
        Vocabulary.from_dict({"max_size": 3, "words": ["<pad>", "<unk>", "a", "b"]})


def test_min_count_keeps_one_off_words_on_unk_and_round_trips():
    from agent.vocab import UNK_ID, Vocabulary

    vocab = Vocabulary(max_size=100, min_count=3)
    assert vocab.ids(["pw1"], grow=True) == [UNK_ID]
    assert vocab.ids(["pw1"], grow=True) == [UNK_ID]
    restored = Vocabulary.from_dict(vocab.to_dict())
    (third,) = restored.ids(["pw1"], grow=True)
    assert third != UNK_ID and restored.ids(["pw1"], grow=False) == [third]
    assert restored.ids(["other"], grow=True) == [UNK_ID]
