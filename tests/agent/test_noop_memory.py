"""The no-op memory: an action that changed nothing in a state is not chosen again there."""

from __future__ import annotations

import torch
from qweb_obs import login_form

from agent import NoopMemory, QOutput, page_key
from agent.policy import best_composite_actions


def q_output(n: int = 3, f: int = 2) -> QOutput:
    """Element 0 click is the best action, element 1 typing field 1 the second best."""
    q_element = torch.tensor([[3.0, 2.0, 0.0]])
    q_kind = torch.zeros(1, n, 2)
    q_field = torch.zeros(1, n, f)
    q_field[0, 1, 1] = 0.5
    q_kind[0, 1, 0] = -5.0  # element 1: typing beats clicking
    return QOutput(q_element=q_element, q_kind=q_kind, q_field=q_field,
                   element_mask=torch.ones(1, n, dtype=torch.bool),
                   kind_mask=torch.tensor([[[True, False], [True, True], [True, False]]]),
                   field_mask=torch.ones(1, f, dtype=torch.bool))


def test_a_noop_is_skipped_in_that_state_only() -> None:
    mem, q = NoopMemory(), q_output()
    assert best_composite_actions(q)[0].tolist() == [0, 0, 0]
    mem.acted(7, (0, 0, 0))
    mem.observe(7)  # the page did not change
    assert best_composite_actions(mem.exclude(q, 7))[0].tolist() == [1, 1, 1]
    assert best_composite_actions(mem.exclude(q, 8))[0].tolist() == [0, 0, 0]  # another state
    # Typing field 1 into element 1 changes nothing either: next comes element 2 (field 0 of 1 is
    # still there: 2 + 0 + 0 = 2 > 0).
    mem.acted(7, (1, 1, 1))
    mem.observe(7)
    assert best_composite_actions(mem.exclude(q, 7))[0].tolist() == [1, 1, 0]
    assert torch.equal(q.q_kind, q_output().q_kind)  # the network output itself is untouched


def test_an_action_that_changed_the_page_is_not_remembered() -> None:
    mem, q = NoopMemory(), q_output()
    mem.acted(7, (0, 0, 0))
    mem.observe(9)
    assert best_composite_actions(mem.exclude(q, 7))[0].tolist() == [0, 0, 0]
    mem.acted(7, (0, 0, 0))
    mem.observe(7)
    mem.reset()  # a new episode forgets
    assert best_composite_actions(mem.exclude(q, 7))[0].tolist() == [0, 0, 0]


def test_page_key_sees_values_and_flags_but_not_boxes() -> None:
    obs = login_form()
    moved = {**obs, "elements": tuple({**e, "bbox": e["bbox"] + 5} for e in obs["elements"])}
    assert page_key(moved) == page_key(obs)
    typed = {**obs, "elements": tuple({**e, "value": "alice"} if i == 2 else e for i, e in enumerate(obs["elements"]))}
    assert page_key(typed) != page_key(obs)
    focused = {**obs, "elements": tuple({**e, "focused": 1} if i == 2 else e for i, e in enumerate(obs["elements"]))}
    assert page_key(focused) != page_key(obs)


def test_loop_memory_skips_any_action_already_taken_in_that_state() -> None:
    mem, q = NoopMemory(loops=True), q_output()
    mem.acted(7, (0, 0, 0))
    mem.observe(8)  # the page changed (a menu opened, say) ...
    mem.acted(8, (1, 0, 0))
    mem.observe(7)  # ... and the next action closed it again: back in state 7
    assert best_composite_actions(mem.exclude(q, 7))[0].tolist() == [1, 1, 1]
    assert NoopMemory().exclude(q, 7) is q  # the plain memory knows nothing of state 7
