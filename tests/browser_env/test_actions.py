"""Action rows and action dicts: the one conversion between the agent's rows and the env's actions."""

from __future__ import annotations

import torch

from browser_env.actions import ActionKind, action_dict, action_row


def test_a_row_and_its_dict_convert_both_ways():
    assert action_dict(torch.tensor([4, 1, 2])) == {"element": 4, "kind": 1, "field": 2}
    assert action_dict((3, ActionKind.TYPE, 0)) == {"element": 3, "kind": 1, "field": 0}
    assert all(type(v) is int for v in action_dict(torch.tensor([4, 1, 2])).values())  # JSON-able, not tensors
    assert action_row({"element": 4, "kind": 1, "field": 2}) == (4, 1, 2)
    assert action_row({"element": 5, "kind": 0}) == (5, 0, 0)  # a click needs no field
    for row in ((0, 0, 0), (7, 1, 3)):
        assert action_row(action_dict(row)) == row
