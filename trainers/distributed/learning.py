"""The learner side's pieces of a Ray run: its device and the policy snapshot the actors act with.

:class:`trainers.dqn.learner.Learner` is the learner; this module places it on a device and
turns it into the snapshot the actors act with.
"""

from __future__ import annotations

import copy
from typing import Any

import torch

from agent import QWeb, Vocabulary
from trainers.dqn.learner import Learner


def learner_device() -> torch.device:
    """``cuda`` when this process sees a GPU, else the CPU."""
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def place_learner(learner: Learner, device: torch.device) -> None:
    """Move the learner's networks to ``device`` (before its first update); ``qweb_td_loss`` follows them."""
    if device.type == "cpu":
        return
    learner.model.to(device)
    learner.target.to(device)
    for state in learner.optimizer.state.values():  # a resumed Adam's moments follow their parameters
        for key, value in state.items():
            if isinstance(value, torch.Tensor) and key != "step":
                state[key] = value.to(device)


class PolicyCopy:
    """The CPU copy of the online network that actors receive and the validation runs on.

    Args:
        model: the learner's online network (any device).
    """

    def __init__(self, model: QWeb) -> None:
        self.source = model
        self.model = copy.deepcopy(model).to("cpu").eval()
        self.version = 0

    def refresh(self, vocab: Vocabulary) -> dict[str, Any]:
        """Copy the online weights now; returns the snapshot an actor loads (``RolloutWorker._load``)."""
        self.model.load_state_dict({k: v.detach().to("cpu") for k, v in self.source.state_dict().items()})
        self.version += 1
        return {"version": self.version, "model": self.model.state_dict(), "vocab": vocab.to_dict()}
