"""QWeb: shapes, masks, padding independence, shallow gates (equations 2 and 3)."""

from __future__ import annotations

import dataclasses
import json

import pytest
import torch
from qweb_obs import element, login_form, observation

from agent import QWeb, QWebConfig, Vocabulary, collate, encode_observation
from agent.encoding import N_FLAGS

CONFIG = QWebConfig(vocab_size=1000, shallow=True)


def calendar() -> dict:
    cells = [element(i + 1, 0, 1, tag="td", text=str(i + 1)) for i in range(12)]
    return observation([("date", "12/04/2026"), ("note", "hi")],
                       [element(0, tag="table", leaf=0), *cells])


def batch_of(*observations: dict, config: QWebConfig = CONFIG):  # noqa: ANN201
    vocab = Vocabulary(1000)
    return collate([encode_observation(o, vocab, config) for o in observations])


@pytest.mark.parametrize("shallow", [True, False])
def test_shapes_and_gradients(shallow: bool) -> None:
    torch.manual_seed(0)
    config = dataclasses.replace(CONFIG, shallow=shallow)
    model = QWeb(config)
    batch = batch_of(login_form(), calendar(), config=config)
    q = model(batch)
    b, n, f = 2, 13, 2
    assert q.q_element.shape == (b, n) and q.element_mask.shape == (b, n)
    assert q.q_kind.shape == (b, n, 2) and q.kind_mask.shape == (b, n, 2)
    assert q.q_field.shape == (b, n, f) and q.field_mask.shape == (b, f)
    for t in (q.q_element, q.q_kind, q.q_field):
        assert torch.isfinite(t).all()
    (q.q_element.sum() + q.q_kind.sum() + q.q_field.sum()).backward()
    assert model.embedding.weight.grad is not None
    assert model.embedding.weight.grad.abs().sum() > 0


def test_config_is_frozen_and_saveable() -> None:
    d = dataclasses.asdict(CONFIG)
    assert QWebConfig(**json.loads(json.dumps(d))) == CONFIG
    with pytest.raises(dataclasses.FrozenInstanceError):
        CONFIG.hidden_dim = 3  # type: ignore[misc]
    with pytest.raises(ValueError):
        QWebConfig(hidden_dim=7)


def test_masks_padding_and_typing() -> None:
    q = QWeb(CONFIG)(batch_of(login_form(), calendar()))
    # Row 0 is the login form (8 elements) padded to 13.
    assert not q.element_mask[0, 8:].any() and not q.kind_mask[0, 8:].any()
    assert q.element_mask[0, :8].tolist() == [False, True, True, True, True, False, True, True]
    # Click allowed wherever the element is; type only into the two text boxes.
    assert torch.equal(q.kind_mask[..., 0], q.element_mask)
    assert q.kind_mask[0, :, 1].nonzero().flatten().tolist() == [2, 3]
    assert not q.kind_mask[0, 6, 1]  # typing into the button is masked
    assert not q.kind_mask[1, :, 1].any()  # nothing in a calendar takes text
    assert q.field_mask.tolist() == [[True, True], [True, True]]


def test_padding_does_not_change_q_values() -> None:
    torch.manual_seed(0)
    model = QWeb(CONFIG).eval()
    vocab = Vocabulary(1000)
    small = encode_observation(login_form(), vocab, CONFIG)
    big = encode_observation(calendar(), vocab, CONFIG)
    alone = model(collate([small]))
    padded = model(collate([big, small]))
    n, f = small.n_elements, small.n_fields
    assert torch.allclose(alone.q_element[0], padded.q_element[1, :n], atol=1e-5)
    assert torch.allclose(alone.q_kind[0], padded.q_kind[1, :n], atol=1e-5)
    assert torch.allclose(alone.q_field[0], padded.q_field[1, :n, :f], atol=1e-5)


def test_more_fields_than_config_refused() -> None:
    batch = batch_of(login_form(), config=CONFIG)
    with pytest.raises(ValueError, match="max_fields"):
        QWeb(dataclasses.replace(CONFIG, max_fields=1))(batch)


def test_shallow_off_has_no_gates() -> None:
    names = {n for n, _ in QWeb(dataclasses.replace(CONFIG, shallow=False)).named_parameters()}
    assert not any("gate" in n or "shallow" in n for n in names)
    names = {n for n, _ in QWeb(CONFIG).named_parameters()}
    assert {"gate_u", "gate_v"} <= names


def test_gates_change_the_output() -> None:
    torch.manual_seed(0)
    model = QWeb(CONFIG)
    batch = batch_of(calendar())
    with torch.no_grad():
        q0 = model(batch)
        model.gate_u.fill_(2.0)
        q1 = model(batch)
        model.gate_v.fill_(-2.0)
        q2 = model(batch)
    assert not torch.allclose(q0.q_element, q1.q_element)
    assert torch.equal(q0.q_field, q1.q_field) and torch.equal(q0.q_kind, q1.q_kind)
    assert not torch.allclose(q1.q_field, q2.q_field)
    assert torch.equal(q1.q_element, q2.q_element)


def test_open_gates_give_the_shallow_q() -> None:
    torch.manual_seed(0)
    model = QWeb(CONFIG)
    batch = batch_of(calendar(), login_form())
    with torch.no_grad():
        shallow_el, shallow_f = model.shallow_q(batch)
        model.gate_u.fill_(40.0)  # sigmoid(u) -> 1 (equation 2)
        model.gate_v.fill_(40.0)  # sigmoid(v) -> 1 (equation 3)
        q = model(batch)
        model.gate_u.fill_(-40.0)
        model.gate_v.fill_(-40.0)
        deep = model(batch)
    assert torch.allclose(q.q_element, shallow_el, atol=1e-6)
    assert torch.allclose(q.q_field, shallow_f[:, None, :].expand_as(q.q_field), atol=1e-6)
    deep_model = QWeb(dataclasses.replace(CONFIG, shallow=False))
    deep_model.load_state_dict(model.state_dict(), strict=False)
    with torch.no_grad():
        off = deep_model(batch)
    assert torch.allclose(deep.q_element, off.q_element, atol=1e-6)
    assert torch.allclose(deep.q_field, off.q_field, atol=1e-6)


def test_shallow_q_prefers_the_matching_cell_after_a_step_towards_it() -> None:
    # The exact-match feature reaches the shallow element Q: raising its weight raises only the
    # matching cell's Q (the "12/04/2026" cell below is the only exact match).
    from agent.encoding import shallow_feature_index

    obs = observation([("date", "12/04/2026")],
                      [element(0, tag="table", leaf=0), element(1, 0, 1, tag="td", text="4"),
                       element(2, 0, 1, tag="td", text="12/04/2026")])
    model = QWeb(CONFIG)
    batch = batch_of(obs)
    with torch.no_grad():
        model.shallow_element_fc.weight.zero_()
        model.shallow_element_fc.bias.zero_()
        model.shallow_element_fc.weight[0, shallow_feature_index("value", "text", "exact")] = 1.0
        q_el, _ = model.shallow_q(batch)
    assert q_el[0].tolist() == pytest.approx([0.0, 0.0, float(torch.tanh(torch.tensor(1.0)))])


def sibling_tree() -> dict:
    """Two fields over a tree with two sibling groups and an orphan (parent 99 is not in it)."""
    return observation(
        [("date", "12/04/2026"), ("to", "LA")],
        [element(0, tag="div", leaf=0), element(1, 0, 1, tag="span", text="4"),
         element(2, 0, 1, tag="span", text="LA"), element(3, 0, 1, tag="div", leaf=0),
         element(4, 3, 2, tag="td", text="12"), element(5, 3, 2, tag="td", text="to LA"),
         element(6, 3, 2, tag="td", text="2026"), element(7, 99, 1, tag="b", text="4")],
    )


def loop_shallow_matrix(batch, row: int = 0) -> torch.Tensor:  # noqa: ANN001 - an ObsBatch
    """(N, F, 2S): each (element, field) cell's shallow features and their mean over its siblings, by a plain loop."""
    s = batch.shallow[row]  # (N, F, S)
    n = int(batch.element_valid[row].sum())
    parent = batch.parent[row].tolist()
    cells = []
    for i in range(s.shape[0]):
        sib = [j for j in range(n) if j != i and parent[j] >= 0 and parent[j] == parent[i]]
        mean = s[sib].sum(0) / max(len(sib), 1) if i < n else torch.zeros_like(s[i])
        cells.append(torch.cat([s[i], mean], -1))
    return torch.stack(cells)


def test_shallow_q_matches_a_loop_reference_with_siblings() -> None:
    # Section 4.1 appends the siblings' shallow encodings; check the vectorised sibling means
    # against a plain loop over the tree.
    torch.manual_seed(1)
    model = QWeb(CONFIG)
    batch = batch_of(sibling_tree(), login_form())
    with torch.no_grad():
        q_el, q_f = model.shallow_q(batch)
        matrix = loop_shallow_matrix(batch)  # (N, F, 2S)
        ref_el = torch.tanh(model.shallow_element_fc(matrix.sum(1))).squeeze(-1)
        ref_f = torch.tanh(model.shallow_field_fc(matrix.sum(0))).squeeze(-1)
    assert torch.allclose(q_el[0], ref_el * model.shallow_element_scale, atol=1e-5)
    assert torch.allclose(q_f[0], ref_f * model.shallow_field_scale, atol=1e-5)


def test_shallow_pairs_match_a_loop_reference_per_element_and_field() -> None:
    # shallow_pairs: the field head reads each (element, field) cell and its siblings' mean of it.
    torch.manual_seed(2)
    config = dataclasses.replace(CONFIG, shallow_pairs=True)
    model = QWeb(config)
    batch = batch_of(sibling_tree(), login_form(), config=config)
    with torch.no_grad():
        q_el, q_f = model.shallow_q(batch)
        matrix = loop_shallow_matrix(batch)  # (N, F, 2S)
        ref_f = torch.tanh(model.shallow_field_fc(matrix)).squeeze(-1)  # (N, F)
        ref_el = torch.tanh(model.shallow_element_fc(matrix.sum(1))).squeeze(-1)
        model.gate_v.fill_(40.0)  # equation 3 with the gate open: the field head is the shallow one
        q = model(batch)
    assert q_f.shape == (2, batch.shallow.shape[1], 2)
    assert torch.allclose(q_f[0], ref_f * model.shallow_field_scale, atol=1e-5)
    assert torch.allclose(q_el[0], ref_el * model.shallow_element_scale, atol=1e-5)  # element head unchanged
    assert torch.allclose(q.q_field, q_f, atol=1e-5)


@pytest.mark.parametrize("pairs", [False, True])
def test_only_shallow_pairs_let_the_shallow_field_choice_depend_on_the_box(pairs: bool) -> None:
    # Two boxes, each labelled by one field's key. With the gate open, equation 3's field Q is one
    # vector for every element: both boxes get the same field. Per pair, each gets its own.
    from agent.encoding import shallow_feature_index

    obs = observation([("from", "Oslo"), ("to", "Rome")],
                      [element(0, tag="form", leaf=0), element(1, 0, 1, tag="input", name="from"),
                       element(2, 0, 1, tag="input", name="to")])
    config = dataclasses.replace(CONFIG, shallow_pairs=pairs)
    model = QWeb(config)
    batch = batch_of(obs, config=config)
    with torch.no_grad():
        model.shallow_field_fc.weight.zero_()
        model.shallow_field_fc.bias.zero_()
        model.shallow_field_fc.weight[0, shallow_feature_index("key", "name", "exact")] = 3.0
        model.gate_v.fill_(40.0)
        best_field = model(batch).q_field[0, 1:].argmax(-1).tolist()  # boxes 1 and 2
    assert best_field == ([0, 1] if pairs else [best_field[0]] * 2)


@pytest.mark.parametrize("acted_flag", [False, True])
def test_shallow_context_matches_a_loop_reference_and_ignores_padding(acted_flag: bool) -> None:
    # shallow_context: each element's shallow Q also reads, per ReLU unit, the most any other
    # element of its own page shows of it, and its flags (with acted_flag, `acted` among them).
    torch.manual_seed(3)
    config = dataclasses.replace(CONFIG, shallow_context=4, acted_flag=acted_flag)
    model = QWeb(config)
    tree = sibling_tree()
    tree["elements"][1]["acted"] = 1  # a flag that differs between elements
    batch = batch_of(tree, login_form(), config=config)
    assert batch.element_flags.shape[-1] == N_FLAGS + acted_flag
    if acted_flag:
        assert batch.element_flags[0, 1, -1].item() == 1.0  # the acted column, last
    with torch.no_grad():
        q_el, _ = model.shallow_q(batch)
        alone, _ = model.shallow_q(batch_of(login_form(), config=config))
        for row in range(2):
            n = int(batch.element_valid[row].sum())
            vec = loop_shallow_matrix(batch, row).sum(1)[:n]  # (n, 2S)
            z = torch.relu(model.shallow_context_fc(vec))  # (n, k)
            others = torch.stack([z[[j for j in range(n) if j != i]].max(0).values for i in range(n)])
            x = torch.cat([vec, others, batch.element_flags[row, :n]], -1)
            ref = torch.tanh(model.shallow_element_fc(x)).squeeze(-1) * model.shallow_element_scale
            assert torch.allclose(q_el[row, :n], ref, atol=1e-5)
    assert torch.allclose(alone[0], q_el[1, :alone.shape[1]], atol=1e-5)


@pytest.mark.parametrize("context", [0, 2])
def test_only_shallow_context_lets_submit_see_a_button_still_to_press(context: int) -> None:
    # social-media-all's trap: Submit's own features are the same whether the Like button is
    # still off (label "Like", matching the instruction) or on ("Liked"). Equation 2 gives Submit
    # the same shallow Q in both states; the pooled context can make it lower while one is left.
    from agent.encoding import shallow_feature_index

    def page(label: str) -> dict:
        return observation([("button", "like")],
                           [element(0, tag="div", leaf=0), element(1, 0, 1, tag="div", leaf=0),
                            element(2, 1, 2, tag="button", text=label),
                            element(3, 0, 1, tag="button", text="Submit")])

    config = dataclasses.replace(CONFIG, shallow_context=context)
    model = QWeb(config)
    with torch.no_grad():
        for p in (model.shallow_element_fc.weight, model.shallow_element_fc.bias):
            p.zero_()
        if context:
            model.shallow_context_fc.weight.zero_()
            model.shallow_context_fc.bias.zero_()
            model.shallow_context_fc.weight[0, shallow_feature_index("value", "text", "exact")] = 1.0
            model.shallow_element_fc.weight[0, -context - N_FLAGS] = -2.0  # unit 0 of the context
        model.shallow_element_fc.bias.fill_(0.5)
        submit = [model.shallow_q(batch_of(page(label), config=config))[0][0, 3].item()
                  for label in ("Like", "Liked")]
    if context:
        assert submit[0] < submit[1] - 0.5  # one still to press: Submit is worth less
    else:
        assert submit[0] == pytest.approx(submit[1])


@pytest.mark.parametrize("flag", [False, True])
def test_only_acted_flag_lets_the_q_values_see_what_this_episode_touched(flag: bool) -> None:
    # click-tab's memoryless trap: two pages that differ only in whether Tab 1 was clicked.
    def page(acted: int) -> dict:
        return observation([("target", "keen")],
                           [element(0, tag="div", leaf=0), element(1, 0, 1, tag="span", text="Tab 1", acted=acted),
                            element(2, 0, 1, tag="span", text="Tab 2", class_="active")])

    torch.manual_seed(4)
    config = dataclasses.replace(CONFIG, acted_flag=flag)
    model = QWeb(config).eval()
    batch = batch_of(page(0), page(1), config=config)
    assert batch.element_flags.shape[-1] == N_FLAGS + flag
    with torch.no_grad():
        q = model(batch).q_element
    assert torch.allclose(q[0], q[1]) != flag


def test_shallow_context_refuses_a_negative_width() -> None:
    with pytest.raises(ValueError, match="shallow_context"):
        QWebConfig(shallow=True, shallow_context=-1)


@pytest.mark.parametrize("from_element", [True, False])
def test_kind_q_reads_rows_of_m_and_optionally_the_element(from_element: bool) -> None:
    torch.manual_seed(0)
    config = dataclasses.replace(CONFIG, kind_from_element=from_element)
    model = QWeb(config)
    assert model.kind_q_fc.in_features == config.max_fields + (config.hidden_dim if from_element else 0)
    batch = batch_of(calendar(), config=config)
    with torch.no_grad():
        # Zero the weights on the rows of M: only the element part (if any) and the bias remain.
        model.kind_q_fc.weight[:, : config.max_fields] = 0.0
        q = model(batch).q_kind[0]  # (N, 2)
    varies = not torch.allclose(q, q[:1].expand_as(q))
    assert varies == from_element


def test_empty_observation_gives_finite_q_and_a_safe_action() -> None:
    from agent import max_composite_q, select_actions

    q = QWeb(CONFIG)(batch_of(observation([], [])))
    assert torch.isfinite(q.q_element).all() and not q.element_mask.any()
    assert select_actions(q, "greedy").tolist() == [[0, 0, 0]]
    assert max_composite_q(q).tolist() == [0.0]
