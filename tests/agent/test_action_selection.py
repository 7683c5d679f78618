"""select_actions, composite_q and max_composite_q (section 3, equation 1)."""

from __future__ import annotations

import itertools

import pytest
import torch

from agent import QOutput, composite_q, max_composite_q, select_actions
from agent.policy import best_composite_actions


def hand_q() -> QOutput:
    """Two observations, three elements, two fields, with hand-picked values and masks."""
    return QOutput(
        q_element=torch.tensor([[1.0, 5.0, 2.0], [0.5, -1.0, 3.0]]),
        q_kind=torch.tensor([[[0.1, 0.2], [0.3, -0.4], [1.0, 2.0]],
                             [[0.0, 0.0], [2.0, 9.0], [-1.0, 0.5]]]),
        q_field=torch.tensor([[[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]],
                              [[0.1, 0.2], [7.0, 8.0], [0.3, 0.4]]]),
        element_mask=torch.tensor([[True, True, True], [True, False, True]]),
        kind_mask=torch.tensor([[[True, False], [True, True], [True, True]],
                                [[True, True], [False, False], [True, True]]]),
        field_mask=torch.tensor([[True, True], [True, False]]),
    )


def random_q(b: int, n: int, f: int, gen: torch.Generator) -> QOutput:
    element_mask = torch.rand(b, n, generator=gen) < 0.4
    kind_mask = torch.stack([element_mask, element_mask & (torch.rand(b, n, generator=gen) < 0.5)], -1)
    field_mask = torch.rand(b, f, generator=gen) < 0.6
    field_mask[:, 0] = True
    return QOutput(
        q_element=torch.randn(b, n, generator=gen), q_kind=torch.randn(b, n, 2, generator=gen),
        q_field=torch.randn(b, n, f, generator=gen), element_mask=element_mask,
        kind_mask=kind_mask, field_mask=field_mask,
    )


def test_composite_q_is_equation_1() -> None:
    q = hand_q()
    actions = torch.tensor([[1, 1, 0], [2, 0, 0]])
    # Row 0: Q_D(1) + Q_C(1, type) + Q_T(1, 0) = 5 - 0.4 + 3; row 1: Q_D(2) + Q_C(2, click).
    assert composite_q(q, actions).tolist() == pytest.approx([7.6, 2.0])
    actions = torch.tensor([[2, 1, 1], [0, 1, 0]])
    assert composite_q(q, actions).tolist() == pytest.approx([2.0 + 2.0 + 6.0, 0.5 + 0.0 + 0.1])
    # For clicks the field column is ignored.
    assert composite_q(q, torch.tensor([[0, 0, 1], [0, 0, 1]])).tolist() == pytest.approx([1.1, 0.5])


def test_composite_q_gradient_reaches_only_the_chosen_entries() -> None:
    q = hand_q()
    for t in (q.q_element, q.q_kind, q.q_field):
        t.requires_grad_(True)
    composite_q(q, torch.tensor([[1, 1, 0], [2, 0, 0]])).sum().backward()
    assert q.q_element.grad.sum() == 2 and q.q_kind.grad.sum() == 2 and q.q_field.grad.sum() == 1
    assert q.q_field.grad[0, 1, 0] == 1


def test_max_composite_q_hand_computed() -> None:
    q = hand_q()
    # Row 0: element 1: 5 + max(0.3, -0.4 + 4) = 8.6; element 2: 2 + max(1, 2 + 6) = 10.
    # Row 1 (field 1 masked, element 1 masked): element 2: 3 + max(-1, 0.5 + 0.3) = 3.8.
    assert max_composite_q(q).tolist() == pytest.approx([10.0, 3.8])
    assert best_composite_actions(q).tolist() == [[2, 1, 1], [2, 1, 0]]


def test_max_composite_q_brute_force() -> None:
    gen = torch.Generator().manual_seed(0)
    q = random_q(16, 7, 3, gen)
    got = max_composite_q(q)
    best = best_composite_actions(q)
    for b in range(16):
        allowed = [
            (e, k, f) for e, k, f in itertools.product(range(7), range(2), range(3))
            if q.element_mask[b, e] and q.kind_mask[b, e, k] and (k == 0 and f == 0 or
                                                                   k == 1 and q.field_mask[b, f])
        ]
        if not allowed:
            assert got[b] == 0
            continue
        values = composite_q(
            QOutput(*(t[b : b + 1].expand(len(allowed), *t.shape[1:]) for t in (
                q.q_element, q.q_kind, q.q_field, q.element_mask, q.kind_mask, q.field_mask))),
            torch.tensor(allowed),
        )
        assert got[b] == pytest.approx(float(values.max()))
        assert tuple(best[b].tolist()) == allowed[int(values.argmax())]


def test_greedy_is_hierarchical() -> None:
    q = hand_q()
    # Row 0: element 1 (Q_D 5), then type (0.3 > -0.4? no: click 0.3 beats type -0.4) -> click.
    # Row 1: element 2 (element 1 masked), type (0.5 > -1), field 0 (field 1 masked).
    assert select_actions(q, "greedy").tolist() == [[1, 0, 0], [2, 1, 0]]


@pytest.mark.parametrize(("mode", "kwargs"), [
    ("greedy", {}), ("epsilon", {"epsilon": 1.0}), ("epsilon", {"epsilon": 0.3}),
    ("softmax", {"temperature": 1.0}), ("softmax", {"temperature": 50.0}),
])
def test_never_picks_masked_actions(mode: str, kwargs: dict) -> None:
    gen = torch.Generator().manual_seed(0)
    for _ in range(20):
        q = random_q(64, 9, 4, gen)
        a = select_actions(q, mode, generator=gen, **kwargs)
        rows = torch.arange(64)
        e, k, f = a.T
        any_el = q.element_mask.any(1)
        assert q.element_mask[rows, e][any_el].all()
        assert q.kind_mask[rows, e, k][any_el].all()
        assert q.field_mask[rows, f][k == 1].all()
        assert (f[k == 0] == 0).all()
        assert (e[~any_el] == 0).all()


def test_epsilon_one_explores_every_allowed_element() -> None:
    gen = torch.Generator().manual_seed(0)
    q = hand_q()
    q.q_element[0] = torch.tensor([100.0, 0.0, 0.0])
    seen = {int(select_actions(q, "epsilon", epsilon=1.0, generator=gen)[0, 0]) for _ in range(200)}
    assert seen == {0, 1, 2}
    greedy = {int(select_actions(q, "epsilon", epsilon=0.0, generator=gen)[0, 0]) for _ in range(50)}
    assert greedy == {0}


def test_softmax_follows_q_and_is_reproducible() -> None:
    q = hand_q()
    q.q_element[0] = torch.tensor([0.0, 2.0, 0.0])
    many = QOutput(*(t[:1].expand(4000, *t.shape[1:]) for t in (
        q.q_element, q.q_kind, q.q_field, q.element_mask, q.kind_mask, q.field_mask)))
    picks = select_actions(many, "softmax", generator=torch.Generator().manual_seed(0))[:, 0]
    share = float((picks == 1).float().mean())
    expected = float(torch.softmax(torch.tensor([0.0, 2.0, 0.0]), 0)[1])
    assert abs(share - expected) < 0.04
    a = select_actions(q, "softmax", generator=torch.Generator().manual_seed(7))
    b = select_actions(q, "softmax", generator=torch.Generator().manual_seed(7))
    assert torch.equal(a, b)


def test_bad_mode_refused() -> None:
    with pytest.raises(ValueError):
        select_actions(hand_q(), "argmax")


def movie_search() -> dict:
    """Three boxes named only by the words beside them (``label_names="nearby"``), and a Search button."""
    from qweb_obs import element, observation

    els = [element(0, tag="div", leaf=0, id="area")]
    for i, label in enumerate(["Director Name", "Released Date", "Movie Genre"]):
        els.append(element(2 * i + 1, 0, 1, tag="div", text=label, class_="label"))
        els.append(element(2 * i + 2, 0, 1, tag="input", type="text", aria_label=label))
    els.append(element(7, 0, 1, tag="button", text="Search"))
    return observation([("genre", "drama"), ("director", "Lee"), ("year", "1999")], els)


def test_exploring_by_matches_types_a_field_into_the_box_named_like_it_far_more_often_than_uniform() -> None:
    from agent import QWeb, QWebConfig, Vocabulary, collate, encode_observation
    from trainers.dqn.learner import behaviour_actions
    from trainers.run.config import DQNConfig

    torch.manual_seed(0)
    config = QWebConfig(vocab_size=1000, shallow=True)
    obs = movie_search()
    batch = collate([encode_observation(obs, Vocabulary(1000), config)] * 4)
    with torch.no_grad():
        q = QWeb(config)(batch)
    director_box, genre_box = 2, 6  # "Director Name" -> field 1, "Movie Genre" -> field 0

    def shares(explore_matches: float, explore_uniform: float = 0.0) -> tuple[float, float]:
        gen = torch.Generator().manual_seed(1)
        dqn = DQNConfig(explore_matches=explore_matches, explore_uniform=explore_uniform)
        rows = torch.cat([behaviour_actions(q, dqn, 1.0, gen, batch) for _ in range(500)])  # every row explores
        right = ((rows[:, 0] == director_box) & (rows[:, 1] == 1) & (rows[:, 2] == 1)) | (
            (rows[:, 0] == genre_box) & (rows[:, 1] == 1) & (rows[:, 2] == 0))
        allowed = q.element_mask[0][rows[:, 0]] & q.kind_mask[0][rows[:, 0], rows[:, 1]]
        return float(right.float().mean()), float(allowed.float().mean())

    uniform, uniform_allowed = shares(0.0)
    matched, matched_allowed = shares(10.0)
    assert uniform_allowed == matched_allowed == 1.0  # both draw allowed actions only
    assert uniform < 0.06 and matched > 4 * uniform, (uniform, matched)
    half, half_allowed = shares(10.0, 0.5)  # half the random actions uniform: between the two
    assert half_allowed == 1.0 and uniform < half < matched and abs(half - (uniform + matched) / 2) < 0.05, (half,)
    with pytest.raises(ValueError, match="needs the observation batch"):
        behaviour_actions(q, DQNConfig(explore_matches=1.0), 1.0, torch.Generator())
