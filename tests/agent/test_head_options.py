"""QWebConfig options beyond the paper: centred lower heads and the value-match signal."""

from __future__ import annotations

import dataclasses

import torch
from qweb_obs import buttons, login_form

from agent import QWeb, QWebConfig, Vocabulary, collate, encode_observation

CONFIG = QWebConfig(vocab_size=1000)


def filled_login_form() -> dict:
    obs = login_form()
    user = next(f["value"] for f in obs["fields"] if f["key"] == "username")
    els = [dict(e) for e in obs["elements"]]
    box = next(i for i, e in enumerate(els) if e["tag"] == "input")
    els[box]["value"] = user
    return {**obs, "elements": tuple(els)}, box


def test_value_field_names_the_field_an_element_holds() -> None:
    obs, box = filled_login_form()
    enc = encode_observation(obs, Vocabulary(1000), CONFIG)
    user_field = [f["key"] for f in obs["fields"]].index("username")
    assert enc.value_field[box] == user_field
    assert (enc.value_field >= 0).sum() == 1  # nothing else holds a field value
    assert (encode_observation(login_form(), Vocabulary(1000), CONFIG).value_field == -1).all()


def test_value_match_within_finds_a_field_inside_a_longer_value() -> None:
    obs, box = filled_login_form()
    user = next(f["value"] for f in obs["fields"] if f["key"] == "username")
    els = [dict(e) for e in obs["elements"]]
    els[box]["value"] = f"Signed in as {user} (admin)"  # the field's words run inside the value
    obs = {**obs, "elements": tuple(els)}
    user_field = [f["key"] for f in obs["fields"]].index("username")
    assert encode_observation(obs, Vocabulary(1000), CONFIG).value_field[box] == -1  # word for word only
    within = dataclasses.replace(CONFIG, value_match_within=True)
    assert encode_observation(obs, Vocabulary(1000), within).value_field[box] == user_field
    els[box]["value"] = f"{user[:-1]}"  # a part of the field's words is not the field
    short = {**obs, "elements": tuple(els)}
    assert encode_observation(short, Vocabulary(1000), within).value_field[box] == -1


def test_centred_heads_average_zero_over_allowed_kinds_and_fields() -> None:
    torch.manual_seed(0)
    config = dataclasses.replace(CONFIG, centered_heads=True, value_match=True)
    obs, _ = filled_login_form()
    q = QWeb(config)(collate([encode_observation(obs, Vocabulary(1000), config)]))
    km = q.kind_mask.float()
    kind_mean = (q.q_kind * km).sum(-1) / km.sum(-1).clamp(min=1)
    assert torch.allclose(kind_mean, torch.zeros_like(kind_mean), atol=1e-6)
    assert torch.allclose(q.q_field.mean(-1), torch.zeros(q.q_field.shape[:2]), atol=1e-6)
    # Not degenerate: typing and clicking an input still get different values.
    typeable = q.kind_mask[0, :, 1]
    assert (q.q_kind[0, typeable, 0] != q.q_kind[0, typeable, 1]).all()


def test_value_match_weight_moves_only_the_matching_entry_of_m() -> None:
    torch.manual_seed(0)
    config = dataclasses.replace(CONFIG, value_match=True)
    obs, box = filled_login_form()
    model = QWeb(config)
    batch = collate([encode_observation(obs, Vocabulary(1000), config)])
    before = model(batch).q_field.detach()
    with torch.no_grad():
        model.value_match_weight.fill_(2.0)
    diff = model(batch).q_field.detach() - before
    user_field = [f["key"] for f in obs["fields"]].index("username")
    assert torch.isclose(diff[0, box, user_field], torch.tensor(2.0))
    diff[0, box, user_field] = 0.0
    assert diff.abs().max() < 1e-6


def test_centred_heads_still_tell_buttons_apart_when_the_instruction_has_no_field() -> None:
    # "Click button ONE, then click button TWO.": the official extractor gives no field, so M is
    # empty and Q(s, a_D) is one value for every element; centring the kind head over a button's
    # only kind made every button's Q the same (general preset version 2 held 0% there).
    torch.manual_seed(0)
    config = dataclasses.replace(CONFIG, centered_heads=True, value_match=True, shallow=True)
    obs = buttons("ONE", ["ONE", "TWO", "cancel"], 0)
    obs = {**obs, "fields": (), "utterance": "Click button ONE, then click button TWO."}
    q = QWeb(config)(collate([encode_observation(obs, Vocabulary(1000), config)]))
    clicks = q.q_element[0, 1:4] + q.q_kind[0, 1:4, 0]  # equation 1 for clicking each button
    assert len(set(clicks.tolist())) == 3
    # With a field, the kind head is still centred over the allowed kinds.
    with_field = QWeb(config)(collate([encode_observation(buttons("ONE", ["ONE", "TWO"], 0), Vocabulary(1000), config)]))
    assert torch.allclose(with_field.q_kind[0, 1:3, 0], torch.zeros(2), atol=1e-6)
