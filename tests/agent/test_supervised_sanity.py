"""A tiny supervised check that QWeb can learn "act on the element the instruction names".

Each observation is a row of buttons with one-word labels and the instruction
{target: <one of the labels>}. QWeb is trained with cross-entropy on Q(s, a_D) over the allowed
elements and must put its largest Q(s, a_D) on the named button on held-out observations.
"""

from __future__ import annotations

import dataclasses
import random
import string

import torch
import torch.nn.functional as F
from qweb_obs import buttons

from agent import QWeb, QWebConfig, Vocabulary, collate, encode_observation, select_actions

CONFIG = QWebConfig(vocab_size=2000, embedding_dim=32, hidden_dim=64, shallow=True)
SEED = 0


def random_words(rng: random.Random, n: int) -> list[str]:
    """``n`` distinct letters-only words."""
    words: set[str] = set()
    while len(words) < n:
        words.add("".join(rng.choices(string.ascii_lowercase, k=5)))
    return sorted(words)


TRAIN_WORDS = random_words(random.Random(1), 60)
UNSEEN_WORDS = [w for w in random_words(random.Random(2), 80) if w not in TRAIN_WORDS][:60]


def make_obs(rng: random.Random, words: list[str]) -> tuple[dict, int]:
    """Buttons labelled "a b" (the target), near misses "a c", "d b", "a b c", "a", and others."""
    a, b, c, d, *rest = rng.sample(words, 4 + 2 * rng.randint(1, 3))
    labels = [f"{a} {b}", f"{a} {c}", f"{d} {b}", f"{a} {b} {c}", a]
    labels += [f"{x} {y}" for x, y in zip(rest[::2], rest[1::2], strict=True)]
    rng.shuffle(labels)
    target = labels.index(f"{a} {b}")
    # Element 0 is the containing div, so the target's index in the tree is target + 1.
    return buttons(labels[target], labels, target), target + 1


def train(config: QWebConfig, steps: int, vocab_size: int, seed: int = 0) -> tuple[QWeb, Vocabulary]:
    torch.manual_seed(seed)
    rng = random.Random(seed)
    vocab = Vocabulary(vocab_size)
    model = QWeb(config)
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    for _ in range(steps):
        pairs = [make_obs(rng, TRAIN_WORDS) for _ in range(16)]
        batch = collate([encode_observation(o, vocab, config) for o, _ in pairs])
        q = model(batch)
        logits = q.q_element.masked_fill(~q.element_mask, -1e9)
        loss = F.cross_entropy(logits, torch.tensor([t for _, t in pairs]))
        opt.zero_grad()
        loss.backward()
        opt.step()
    vocab.freeze()
    return model.eval(), vocab


def accuracy(model: QWeb, vocab: Vocabulary, words: list[str], seed: int = 123) -> float:
    rng = random.Random(seed)
    pairs = [make_obs(rng, words) for _ in range(200)]
    batch = collate([encode_observation(o, vocab, model.config, grow=False) for o, _ in pairs])
    with torch.no_grad():
        picks = select_actions(model(batch), "greedy")[:, 0]
    return float((picks == torch.tensor([t for _, t in pairs])).float().mean())


def test_shallow_qweb_finds_named_element_even_with_unseen_words() -> None:
    # A small vocabulary fills up early, so most training words are <unk> (as with hundreds of
    # airports in the paper); the held-out words were never seen at all.
    untrained, vocab = train(CONFIG, steps=0, vocab_size=40, seed=SEED)
    assert accuracy(untrained, vocab, UNSEEN_WORDS) < 0.5  # the seed's initial weights are wrong
    model, vocab = train(CONFIG, steps=300, vocab_size=40, seed=SEED)
    assert not any(w in vocab for w in UNSEEN_WORDS)
    assert accuracy(model, vocab, TRAIN_WORDS) >= 0.95
    assert accuracy(model, vocab, UNSEEN_WORDS) >= 0.95


def test_deep_qweb_learns_seen_words_but_not_unseen_ones() -> None:
    deep = dataclasses.replace(CONFIG, shallow=False)
    model, vocab = train(deep, steps=300, vocab_size=2000, seed=SEED)
    assert accuracy(model, vocab, TRAIN_WORDS) >= 0.85
    # Without shallow encodings the unseen words are all <unk>: near chance (about 1 in 7).
    assert accuracy(model, vocab, UNSEEN_WORDS) < 0.5
