"""Greedy evaluation of a QWeb policy (a live network or a checkpoint)."""

from __future__ import annotations

import os
from typing import Any

import torch

from agent import NoopMemory, QOutput, best_composite_actions, collate, encode_observation, page_key, select_actions
from browser_env.actions import action_dict, action_row
from trainers.run.checkpoint import load_policy


def greedy_actions(q: QOutput, greedy: str = "composite") -> torch.Tensor:
    """Greedy (B, 3) action rows.

    "composite" maximises equation 1 over every allowed (element, kind, field), the action
    the TD target's max assumes. "hierarchical" picks the element by Q(s, a_D) alone, then
    the kind, then the field, as the paper executes its policy (section 3). The two differ
    whenever the element head alone ranks elements differently from their best composite
    value; on the fake form task a trained net collapsed to 0 success hierarchically while
    its composite argmax solved every episode.
    """
    if greedy == "composite":
        return best_composite_actions(q)
    return select_actions(q, "greedy")


class GreedyPolicy:
    """Acts greedily with a QWeb network; the ``trainers.evaluation.rollout.Policy`` protocol.

    Words never seen in training map to ``<unk>`` (the vocabulary does not grow).

    Args:
        model: the ``agent.QWeb`` network.
        vocab: its ``agent.Vocabulary``.
        config: its ``agent.QWebConfig``.
        name: how evaluation results name the policy.
        task: the task it was trained on, if known.
        greedy: "composite" (argmax of equation 1 over all allowed actions) or
            "hierarchical" (element, then kind, then field; paper section 3).
        avoid_noops: skip actions that left the page unchanged in the same state earlier in
            the episode (``agent.NoopMemory``; composite greedy only).
        avoid_loops: skip every action already taken in the same state this episode.
        element_cap: most DOM elements its training observed (the default of its evaluations).
        label_names: how its training read form controls' names (``WebEnv(label_names=...)``;
            None: the task's), which its evaluations read with too.
    """

    def __init__(
        self,
        model: torch.nn.Module,
        vocab: Any,
        config: Any,
        name: str = "qweb",
        task: str | None = None,
        greedy: str = "composite",
        avoid_noops: bool = False,
        avoid_loops: bool = False,
        element_cap: int = 100,
        label_names: str | None = None,
    ) -> None:
        """Wrap the network."""
        if greedy not in ("composite", "hierarchical"):
            raise ValueError(f"greedy must be composite or hierarchical, not {greedy!r}")
        self.model = model
        self.vocab = vocab
        self.config = config
        self.name = name
        self.task = task
        self.element_cap = int(element_cap)
        self.label_names = label_names
        self.greedy = greedy
        self.noops = NoopMemory(loops=avoid_loops) if avoid_noops or avoid_loops else None

    def page_kwargs(self, element_cap: int | None = None) -> dict[str, Any]:
        """The env arguments that show pages as its training saw them (``element_cap`` overrides the cap)."""
        return {"element_cap": int(element_cap if element_cap is not None else self.element_cap),
                **({"label_names": self.label_names} if self.label_names is not None else {})}

    @torch.no_grad()
    def q_values(self, obs: dict) -> QOutput:
        """Q values of every atomic action in ``obs`` (batch of one)."""
        return self.q_values_batch([obs])

    @torch.no_grad()
    def q_values_batch(self, observations: list[dict]) -> QOutput:
        """Q values of every atomic action of each observation, one forward pass (a batch row each)."""
        was_training = self.model.training
        self.model.eval()
        try:
            encoded = [encode_observation(obs, self.vocab, self.config, grow=False) for obs in observations]
            return self.model(collate(encoded))
        finally:
            self.model.train(was_training)

    def greedy_action(self, obs: dict) -> dict:
        """The greedy env action for an observation."""
        return self.action_from_q(self.q_values(obs))

    def action_from_q(self, q: QOutput) -> dict:
        """The greedy env action of a batch-of-one ``QOutput``."""
        return action_dict(greedy_actions(q, self.greedy)[0])

    def begin(self, seed: int) -> None:
        """A new episode: forget its no-ops."""
        if self.noops is not None:
            self.noops.reset()

    def decide(self, obs: dict, info: dict | None = None) -> tuple[dict, QOutput]:
        """The action this policy takes in ``obs`` and the Q values it chose it from.

        With a no-op or loop memory the returned Q values are those left after its
        exclusions (what ``qweb record`` shows), and the memory records the action.
        """
        if self.noops is not None and info is not None and info.get("steps") == 0:
            self.noops.reset()  # a reset observation (also when begin() was not called)
        actions, q = self.decide_batch([obs], [self.noops])
        return actions[0], q

    def decide_batch(self, observations: list[dict], memories: list[NoopMemory | None]) -> tuple[list[dict], QOutput]:
        """The actions taken in several pages at once, each with its own episode's no-op memory (or None)."""
        q = self.q_values_batch(observations)
        keys = [page_key(obs) if memory is not None else 0 for obs, memory in zip(observations, memories, strict=True)]
        for row, (memory, key) in enumerate(zip(memories, keys, strict=True)):
            if memory is not None:
                memory.observe(key)
                q = memory.exclude(q, key, row)
        rows = greedy_actions(q, self.greedy)
        actions = [action_dict(rows[i]) for i in range(len(observations))]
        for memory, key, action in zip(memories, keys, actions, strict=True):
            if memory is not None:
                memory.acted(key, action_row(action))
        return actions, q

    def act(self, env: Any, obs: dict, info: dict | None = None) -> dict:
        """The greedy action (signature of ``trainers.evaluation.rollout.Policy``; env unused)."""
        return self.decide(obs, info)[0]


def make_checkpoint_policy(path: str | os.PathLike, avoid_loops: bool = False) -> GreedyPolicy:
    """Load a checkpoint as a greedy policy for ``qweb eval --policy PATH``.

    ``avoid_loops`` turns the loop memory on even when the run was trained without it (a
    choice of how to act, like the greedy mode; ``qweb eval --avoid-loops``).

    Raises:
        trainers.run.checkpoint.CheckpointError: when the checkpoint cannot be used.
    """
    loaded = load_policy(path)
    return GreedyPolicy(loaded.model, loaded.vocab, loaded.config, name=str(path), task=loaded.task,
                        greedy=loaded.greedy, avoid_noops=loaded.avoid_noops,
                        avoid_loops=loaded.avoid_loops or avoid_loops, element_cap=loaded.element_cap,
                        label_names=loaded.label_names)
