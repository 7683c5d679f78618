"""encode_observation and collate: tokens, overlaps, shallow features, masks, caching."""

from __future__ import annotations

import dataclasses

import pytest
import torch
from qweb_obs import buttons, element, login_form, observation

from agent import QWeb, QWebConfig, Vocabulary, collate, encode_observation
from agent.encoding import ATTRIBUTES, N_SHALLOW, shallow_feature_index

CONFIG = QWebConfig(vocab_size=1000)


def calendar() -> dict:
    cells = [element(i + 1, 0, 1, tag="td", text=str(i + 1)) for i in range(10)]
    return observation([("date", "12/04/2026")],
                       [element(0, tag="table", leaf=0, class_="calendar"), *cells])


def test_sizes_and_refs() -> None:
    obs = login_form()
    enc = encode_observation(obs, Vocabulary(1000), CONFIG)
    assert enc.n_elements == 8 and enc.n_fields == 2
    assert enc.refs == [el["ref"] for el in obs["elements"]]
    assert enc.element_tokens.shape == (8, len(ATTRIBUTES), CONFIG.attr_tokens)
    assert enc.key_tokens.shape == (2, CONFIG.field_tokens)
    assert enc.parent.tolist() == [-1, 0, 0, 0, 0, 0, 0, 6]
    assert not enc.element_tokens.dtype.is_floating_point


def test_attribute_tokens_truncated() -> None:
    obs = observation([("k", "v")], [element(0, text="one two three four five six seven eight")])
    enc = encode_observation(obs, Vocabulary(1000), dataclasses.replace(CONFIG, attr_tokens=3))
    text = enc.element_tokens[0, ATTRIBUTES.index("text")]
    assert (text != 0).sum() == 3


def test_action_masks() -> None:
    enc = encode_observation(login_form(), Vocabulary(1000), CONFIG)
    # form: not a leaf; label, text, password, checkbox: yes; hidden: no; button (non-leaf): yes.
    assert enc.element_allowed.tolist() == [False, True, True, True, True, False, True, True]
    # Typing only into the visible text-like inputs.
    assert enc.type_allowed.tolist() == [False, False, True, True, False, False, False, False]


def test_date_overlaps_calendar_cell() -> None:
    vocab = Vocabulary(1000)
    enc = encode_observation(calendar(), vocab, CONFIG)
    four = vocab.ids(["4"], grow=False)[0]
    twelve = vocab.ids(["12"], grow=False)[0]
    pos = enc.overlap_pos.tolist()
    toks = enc.overlap_token.tolist()
    # Cell "4" is element 4, cell "12" does not exist (ten cells), cell "1" shares nothing.
    assert [4, 0] in pos and toks[pos.index([4, 0])] == four
    assert twelve not in toks
    assert all(p[0] in (4,) for p in pos)
    assert torch.allclose(enc.overlap_weight, torch.ones(len(pos)))


def test_overlap_weights_average_words_then_attributes() -> None:
    obs = observation([("from", "san francisco")],
                      [element(0, tag="input", id="from", placeholder="san francisco ca")])
    vocab = Vocabulary(1000)
    enc = encode_observation(obs, vocab, CONFIG)
    got = {vocab.word(t): w for t, w in zip(enc.overlap_token.tolist(), enc.overlap_weight.tolist(), strict=True)}
    # Two attributes overlap: id ("from", 1 word) and placeholder ("san", "francisco").
    assert got == pytest.approx({"from": 0.5, "san": 0.25, "francisco": 0.25})


def test_shallow_features() -> None:
    vocab = Vocabulary(1000)
    obs = observation(
        [("date", "12/04/2026")],
        [element(0, tag="table", leaf=0), element(1, 0, 1, tag="td", text="4"),
         element(2, 0, 1, tag="td", text="12/04/2026"), element(3, 0, 1, tag="td", text="5")],
    )
    enc = encode_observation(obs, vocab, CONFIG)
    dense = torch.zeros(enc.n_elements, enc.n_fields, N_SHALLOW)
    sp = enc.shallow_pos.long()
    dense[sp[:, 0], sp[:, 1], sp[:, 2]] = enc.shallow_value

    def feat(i: int, part: str, attr: str, sim: str) -> float:
        return float(dense[i, 0, shallow_feature_index(part, attr, sim)])

    assert feat(1, "value", "text", "jaccard") == pytest.approx(1 / 3)
    assert feat(1, "value", "text", "superset") == 1.0  # the cell's words are all in the value
    assert feat(1, "value", "text", "subset") == 0.0
    assert feat(1, "value", "text", "exact") == 0.0
    for sim in ("jaccard", "subset", "superset", "exact"):
        assert feat(2, "value", "text", sim) == 1.0
    assert dense[3].abs().sum() == 0 and dense[0].abs().sum() == 0
    assert feat(1, "key", "text", "jaccard") == 0.0


def test_unseen_words_without_grow_are_unk_but_still_overlap() -> None:
    vocab = Vocabulary(1000)
    vocab.freeze()
    enc = encode_observation(calendar(), vocab, CONFIG, grow=True)
    assert len(vocab) == 2
    assert set(enc.element_tokens.unique().tolist()) <= {0, 1}
    assert enc.overlap_token.numel() == 1 and enc.shallow_value.numel() > 0


def test_too_many_fields_and_vocab_too_big_are_refused() -> None:
    obs = observation([(f"k{i}", "v") for i in range(CONFIG.max_fields + 1)], [element(0)])
    with pytest.raises(ValueError, match="max_fields"):
        encode_observation(obs, Vocabulary(1000), CONFIG)
    with pytest.raises(ValueError, match="vocab_size"):
        encode_observation(login_form(), Vocabulary(5000), CONFIG)


def test_encode_once_collate_twice_gives_equal_tensors() -> None:
    vocab = Vocabulary(1000)
    encoded = [encode_observation(o, vocab, CONFIG) for o in (login_form(), calendar())]
    before = [dataclasses.asdict(e) for e in encoded]
    first, second = collate(encoded), collate(encoded)
    for f in dataclasses.fields(first):
        assert torch.equal(getattr(first, f.name), getattr(second, f.name)), f.name
    for b, e in zip(before, encoded, strict=True):  # collate leaves the cached encodings alone
        for k, v in b.items():
            now = getattr(e, k)
            assert torch.equal(v, now) if isinstance(v, torch.Tensor) else v == now


def test_collate_pads() -> None:
    vocab = Vocabulary(1000)
    small = encode_observation(observation([("a", "b")], [element(0, text="b")]), vocab, CONFIG)
    big = encode_observation(login_form(), vocab, CONFIG)
    batch = collate([small, big])
    assert batch.batch_size == 2
    assert batch.element_tokens.shape[:2] == (2, 8) and batch.shallow.shape == (2, 8, 2, N_SHALLOW)
    assert batch.element_valid[0].tolist() == [True] + [False] * 7
    assert batch.field_valid.tolist() == [[True, False], [True, True]]
    assert not batch.element_mask[0, 1:].any() and not batch.type_mask[0, 1:].any()
    assert (batch.element_tokens[0, 1:] == 0).all() and (batch.shallow[0, 1:] == 0).all()
    # Flat overlap indices point into the right rows.
    assert set((batch.overlap_element // 8).tolist()) == {0, 1}
    assert (batch.overlap_field // 2 == batch.overlap_element // 8).all()


def test_empty_observation_collates() -> None:
    enc = encode_observation(observation([], []), Vocabulary(1000), CONFIG)
    batch = collate([enc])
    assert batch.element_tokens.shape[1] == 1 and not batch.element_valid.any()
    assert not batch.field_valid.any()


def test_keep_case_tells_okay_from_okay() -> None:
    # The official click-button page can show "okay" and "Okay" side by side and ask for one.
    obs = buttons("Okay", ["okay", "Okay"], 1)
    lower = encode_observation(obs, Vocabulary(1000), CONFIG)
    rows = lambda enc: sorted(enc.overlap_pos[:, 0].tolist())  # noqa: E731 - elements with an overlap word
    assert rows(lower) == [1, 2]  # lower-cased, both buttons overlap the target
    assert torch.equal(lower.element_tokens[1], lower.element_tokens[2])
    kept = encode_observation(obs, Vocabulary(1000), dataclasses.replace(CONFIG, keep_case=True))
    assert rows(kept) == [2]  # only the button written as the instruction writes it
    assert not torch.equal(kept.element_tokens[1], kept.element_tokens[2])


def test_exact_text_tells_a_link_from_the_same_word_with_a_full_stop() -> None:
    # Official click-link: the links "in" and "in." on one page, and the instruction asks for "in";
    # the words of both are "in", so every word feature matches them alike.
    obs = buttons("in", ["in.", "in"], 1)
    plain = encode_observation(obs, Vocabulary(1000), CONFIG)
    assert torch.equal(plain.element_tokens[1], plain.element_tokens[2]) and torch.equal(
        plain.element_flags[1], plain.element_flags[2])
    for config in (dataclasses.replace(CONFIG, exact_text=True),
                   dataclasses.replace(CONFIG, exact_text=True, keep_case=True, fold_matches=True)):
        enc = encode_observation(obs, Vocabulary(1000), config)
        assert enc.element_flags.shape[1] == plain.element_flags.shape[1] + 1
        assert enc.element_flags[:, -1].tolist() == [0, 0, 1]  # the form, "in.", then "in"
        q = QWeb(config)(collate([enc]))  # the network takes the extra flag
        assert torch.isfinite(q.q_element[q.element_mask]).all()
    kept = encode_observation(buttons("In", ["in", "In"], 1), Vocabulary(1000), dataclasses.replace(
        CONFIG, exact_text=True, keep_case=True))
    assert kept.element_flags[:, -1].tolist() == [0, 0, 1]  # case kept: only "In"


def test_label_checked_shows_a_labels_tick_on_the_label_itself() -> None:
    # Official click-checkboxes: each box sits inside its label, and clicking the label toggles it;
    # only the box shows `checked`, so a policy looking at the label cannot tell whether it is ticked.
    def page(ticked: list[int]) -> dict:
        els = [element(0, tag="div", leaf=0, id="area")]
        for i, word in enumerate(("hK", "Nps")):
            els += [element(1 + 2 * i, 0, 1, tag="label", text=word, leaf=0),
                    element(2 + 2 * i, 1 + 2 * i, 2, tag="input", type="checkbox", checked=int(i in ticked))]
        return observation([("target 0", "hK")], els + [element(5, 0, 1, tag="button", text="Submit")])

    config = dataclasses.replace(CONFIG, label_checked=True)
    flags = lambda obs: encode_observation(obs, Vocabulary(1000), config).element_flags[:, -1].tolist()  # noqa: E731
    assert flags(page([])) == [0, 0, 0, 0, 0, 0]
    assert flags(page([0])) == [0, 1, 0, 0, 0, 0]  # hK's label; the box keeps its own `checked` flag
    assert flags(page([0, 1])) == [0, 1, 0, 1, 0, 0]
    q = QWeb(config)(collate([encode_observation(page([1]), Vocabulary(1000), config)]))
    assert torch.isfinite(q.q_element[q.element_mask]).all()


def test_value_slots_embed_a_named_word_as_its_field_not_as_itself() -> None:
    # navigate-tree: a seed failed every episode that asked for one of its 72 names; with slots
    # the target's words get the field's slot wherever they occur, whatever the name.
    slotted = dataclasses.replace(CONFIG, value_slots=True)
    vocab, plain_vocab = Vocabulary(1000), Vocabulary(1000)
    text = ATTRIBUTES.index("text")
    seen = []
    for target, words in (("Lucian", ["Brigid", "Lucian"]), ("Brigid", ["Brigid", "Lucian"])):
        obs = buttons(target, words, words.index(target))
        enc, plain = encode_observation(obs, vocab, slotted), encode_observation(obs, plain_vocab, CONFIG)
        at = 1 + words.index(target)
        other = 1 + 1 - words.index(target)
        seen.append((enc.element_tokens[at, text, 0].item(), enc.value_tokens[0, 0].item(),
                     enc.overlap_token.tolist(), plain.element_tokens[at, text, 0].item()))
        assert enc.element_tokens[other, text, 0] != enc.element_tokens[at, text, 0]  # the other name is itself
        assert torch.equal(enc.shallow_pos, plain.shallow_pos) and torch.equal(enc.shallow_value, plain.shallow_value)
        assert torch.equal(enc.key_tokens, plain.key_tokens)  # keys keep their words
    (slot_a, value_a, overlap_a, plain_a), (slot_b, value_b, overlap_b, plain_b) = seen
    assert slot_a == slot_b == value_a == value_b and overlap_a == overlap_b == [slot_a]
    assert plain_a != plain_b  # without slots each name is its own word
    assert "<value 0>" in vocab.to_dict()["words"] and "<value 0>" not in plain_vocab.to_dict()["words"]


def test_whole_value_slots_give_the_slot_only_to_a_whole_run_of_the_value() -> None:
    # social-media-all: "@carter22" is tokenised "carter", "22"; per word, another user's "@ivan22"
    # and the display name "Carter Nakamura" held the slot too, and a dev seed's remaining
    # failures pressed such posts' buttons. Whole, only the run "carter 22" is the slot.
    per_word = dataclasses.replace(CONFIG, value_slots=True)
    whole = dataclasses.replace(per_word, whole_value_slots=True)
    els = [element(0, tag="div", leaf=0, id="feed"), element(1, 0, 1, tag="span", text="@carter22"),
           element(2, 0, 1, tag="span", text="@ivan22"), element(3, 0, 1, tag="span", text="Carter Nakamura"),
           element(4, 0, 1, tag="button", text="Retweet")]
    obs = observation([("button", "retweet"), ("user", "carter22")], els)
    text = ATTRIBUTES.index("text")
    for config, slotted_elements in ((per_word, {1, 2, 3}), (whole, {1})):
        vocab = Vocabulary(1000)
        enc = encode_observation(obs, vocab, config)
        slot = vocab.ids(["<value 1>"], grow=False)[0]
        holds = {i for i in range(5) if slot in enc.element_tokens[i, text].tolist()}
        assert holds == slotted_elements, config
        assert enc.element_tokens[1, text, :2].tolist() == [slot, slot]
        overlap = {int(i): [] for i in enc.overlap_pos[:, 0]}
        for (i, _), tok in zip(enc.overlap_pos.tolist(), enc.overlap_token.tolist(), strict=True):
            overlap[i].append(tok)
        assert {i for i, toks in overlap.items() if slot in toks} == slotted_elements
        assert enc.element_tokens[4, text, 0] == vocab.ids(["<value 0>"], grow=False)[0]  # a one-word value: as before


def test_fold_matches_lets_a_word_match_in_any_case_while_slots_keep_it() -> None:
    # Official social-media-all: the instruction says "Share", the button's only word is its class
    # "share"; with keep_case alone no word matched. Folded, the matches see it, and the value
    # slot still goes only to the word as written ("Okay", not "okay": click-button's two buttons).
    cased = dataclasses.replace(CONFIG, keep_case=True, value_slots=True)
    folded = dataclasses.replace(cased, fold_matches=True)
    obs = buttons("Okay", ["Okay", "okay", "cancel"], 0)
    els = [dict(e) for e in obs["elements"]]
    els[3]["text"], els[3]["class"] = "", "share okay"
    # (the official key is "button", which every <button>'s tag would match too)
    obs = {**obs, "elements": tuple(els), "fields": ({"key": "target", "value": "Okay"}, {"key": "action", "value": "Share"})}
    text = ATTRIBUTES.index("text")
    vocab = Vocabulary(1000)
    plain, enc = encode_observation(obs, Vocabulary(1000), cased), encode_observation(obs, vocab, folded)
    matched = lambda e: {int(i) for i in e.shallow_pos[:, 0]}  # noqa: E731 - elements with a word match
    assert matched(plain) == {1} and matched(enc) == {1, 2, 3}
    assert {int(f) for el, f in enc.shallow_pos[:, :2].tolist() if el == 3} == {0, 1}  # "share" and "okay", folded
    slot = vocab.ids(["<value 0>"], False)[0]
    assert enc.element_tokens[1, text, 0] == slot != enc.element_tokens[2, text, 0]  # "okay" is itself
    assert enc.value_tokens[0, 0] == slot and vocab.word(int(enc.key_tokens[1, 0])) == "action"  # embedded as written


def test_join_matches_reads_a_split_spelling_as_the_instruction_word() -> None:
    # A sign-up form (form-signup): the box labelled "User name" is the username's, and its word
    # "name" is the key of another field. Whole words match it with the field "name" only; with
    # join_matches its two words are the key "username", and "E-mail" is the key "email".
    obs = observation([("name", "Ann Lee"), ("username", "annl"), ("email", "a@b.org")], [
        element(0, tag="form", leaf=0),
        element(1, 0, 1, tag="input", type="text", aria_label="Full name"),
        element(2, 0, 1, tag="input", type="text", aria_label="User name"),
        element(3, 0, 1, tag="input", type="text", aria_label="E-mail address"),
    ])
    joined = dataclasses.replace(CONFIG, shallow=True, join_matches=True)
    plain = encode_observation(obs, Vocabulary(1000), dataclasses.replace(joined, join_matches=False))
    enc = encode_observation(obs, Vocabulary(1000), joined)
    fields_of = lambda e, i: {f for el, f, _ in e.shallow_pos.tolist() if el == i}  # noqa: E731
    assert fields_of(plain, 2) == {0} and fields_of(enc, 2) == {1}
    assert fields_of(plain, 3) == set() and fields_of(enc, 3) == {2}
    assert fields_of(plain, 1) == fields_of(enc, 1) == {0}  # "Full name" joins into no instruction word
    exact = shallow_feature_index("key", "aria_label", "exact")
    assert [el for el, f, k in enc.shallow_pos.tolist() if k == exact] == [2]  # "username" == the key
    assert torch.equal(enc.element_tokens, plain.element_tokens)  # embeddings keep the page's words
