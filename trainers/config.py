"""Training configuration: frozen dataclasses and the CLI generated from them.

Field names follow Stable-Baselines3 (``learning_starts``, ``target_update_interval``,
``exploration_final_eps``, ...). Every field carries a one-line docstring (the string
literal right below it); :func:`add_config_arguments` turns those into ``--option`` help,
so the CLI and the config cannot drift apart. The whole config is saved in every
checkpoint as ``dataclasses.asdict``.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import textwrap
import typing
from dataclasses import dataclass, field
from typing import Any, Literal, TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class DQNConfig:
    """Hyper-parameters of the DQN learner (paper Algorithm 2, SB3 names)."""

    learning_rate: float = 1e-3
    """Adam step size."""
    final_learning_rate: float = 0.0
    """Step size a linear decay from lr_decay_start reaches (0 = constant learning_rate)."""
    lr_decay_start: int = 0
    """Env step where the decay to final_learning_rate begins."""
    lr_decay_steps: int = 0
    """Steps the decay lasts before the step size holds (0: until the run's --steps; a resume keeps past rates)."""
    lr_corners: str = ""
    """After the decay, STEP:RATE corners (comma or space apart) the step size runs through linearly, then holds."""
    buffer_size: int = 25_000
    """Replay buffer capacity in transitions (the paper's 25000)."""
    learning_starts: int = 200
    """Env steps collected before the first gradient step."""
    batch_size: int = 32
    """Transitions per gradient step."""
    gamma: float = 0.9
    """Discount factor of the TD target (0.9 widens the gap between the right action and a no-op)."""
    n_steps: int = 1
    """Steps per return in the TD target (1 = one-step DQN as in the paper)."""
    value_clip: float = 0.0
    """Clamp bootstrapped next values to [-value_clip, value_clip] (0 = off; 1 bounds them by the +1 success reward)."""
    train_freq: int = 1
    """Env steps between two rounds of gradient steps."""
    gradient_steps: int = 1
    """Gradient steps per round."""
    target_update_interval: int = 1
    """Env steps between target network syncs."""
    tau: float = 0.01
    """Polyak coefficient of the target sync (1.0 = hard copy)."""
    max_grad_norm: float = 10.0
    """Gradient clipping threshold (global L2 norm)."""
    exploration: Literal["epsilon", "softmax"] = "epsilon"
    """Behaviour policy: sample from the Q distribution (Algorithm 2) or epsilon-greedy."""
    exploration_initial_eps: float = 1.0
    """Epsilon at step 0 (epsilon mode)."""
    exploration_final_eps: float = 0.05
    """Epsilon after the decay (epsilon mode)."""
    exploration_fraction: float = 0.3
    """Share of the run over which epsilon decays linearly (of the --steps it was started with; a resume keeps it)."""
    temperature: float = 1.0
    """Softmax temperature of the behaviour policy (softmax mode)."""
    greedy: Literal["composite", "hierarchical"] = "composite"
    """Greedy action: argmax of the composite Q (what the max target assumes) or level by level (paper section 3)."""
    avoid_noops: bool = False
    """Never repeat, within an episode, an action that left the page unchanged in the same state (acting only)."""
    avoid_loops: bool = False
    """Never take, within an episode, an action already taken in the same page state (acting only; implies avoid_noops)."""
    double_q: bool = True
    """Pick next actions with the online net, value them with the target net."""
    eval_interval: int = 1000
    """Env steps between greedy evaluations (0 = only at the end)."""
    eval_episodes: int = 20
    """Held-out episodes per evaluation."""
    checkpoint_interval: int = 1000
    """Env steps between checkpoints (written at the next episode end)."""
    log_interval: int = 100
    """Env steps between metric lines."""
    seed: int = 0
    """Run seed: training seeds, network init, exploration and replay sampling."""
    torch_threads: int = 1
    """Intra-op threads of torch; 1 is far faster for this small net next to a browser."""
    num_envs: int = 1
    """Pages stepped together in one browser while collecting (one batched forward pass acts for all)."""

    def __post_init__(self) -> None:
        from trainers.schedules import lr_corners  # schedules imports this module

        lr_corners(self)  # a malformed --lr-corners is refused before any training starts


@dataclass(frozen=True)
class RewardConfig:
    """Potential-based reward augmentation (paper section 4.2)."""

    augment: bool = field(default=False, metadata={"flag": "--augment-reward"})
    """Add gamma * (potential' - potential) to every step's reward."""
    gamma: float = 0.9
    """Scale of the potential difference; keep it equal to the DQN gamma (Ng et al. 1999)."""


@dataclass(frozen=True)
class CurriculumConfig:
    """Curriculum learning (paper section 4.3)."""

    kind: Literal["none", "warm-start", "goal-sim"] = field(default="none", metadata={"flag": "--curriculum"})
    """none, warm-start (Algorithm 1) or goal-sim (goal simulation)."""
    initial_p: float = 0.85
    """Warm-start: probability that the oracle pre-solves each goal item at step 0."""
    decay_steps: int = 5000
    """Env steps over which p decays to 0 (warm-start) or K grows to all goal items (goal-sim)."""
    p_decay: Literal["linear", "geometric"] = "linear"
    """Warm-start: p falls linearly, or by a constant factor per env step (Algorithm 1) to final_p."""
    final_p: float = 0.05
    """Warm-start, geometric decay: p at decay_steps, after which p is 0 (the original task)."""
    subgoal_instruction: Literal["subset", "full"] = "subset"
    """Goal-sim: the agent sees the sub-goal's instruction fields only (subset) or all (full)."""
    mix_share: float = 0.0
    """Share of episodes from mix_start on that keep the curriculum at a level drawn uniformly."""
    mix_start: int = 0
    """Env step from which mix_share applies; 0: where the ramp ends (decay_steps)."""

    def __post_init__(self) -> None:
        for name in ("initial_p", "mix_share"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"curriculum {name} must be within [0, 1], not {getattr(self, name)}")
        if self.p_decay == "geometric" and not 0.0 < self.final_p <= self.initial_p:
            raise ValueError(f"curriculum final_p must be within (0, initial_p={self.initial_p}] for the "
                             f"geometric decay, not {self.final_p}")
        if self.mix_start < 0 or self.decay_steps < 0:
            raise ValueError("curriculum decay_steps and mix_start must be 0 or more")


# Each config class has its own option prefix so that names never collide
# (``DQNConfig.gamma`` is ``--gamma``, ``RewardConfig.gamma`` is ``--reward-gamma``).
PREFIXES: dict[type, str] = {DQNConfig: "", RewardConfig: "reward", CurriculumConfig: "curriculum"}


def field_docs(cls: type) -> dict[str, str]:
    """Read the one-line docstrings written under each dataclass field.

    Args:
        cls: a dataclass.

    Returns:
        Field name to docstring (fields without one are absent).
    """
    try:
        source = textwrap.dedent(inspect.getsource(cls))
    except (OSError, TypeError):
        return {}
    body = ast.parse(source).body[0]
    docs: dict[str, str] = {}
    stmts = getattr(body, "body", [])
    for stmt, nxt in zip(stmts, stmts[1:], strict=False):
        if (
            isinstance(stmt, ast.AnnAssign)
            and isinstance(stmt.target, ast.Name)
            and isinstance(nxt, ast.Expr)
            and isinstance(nxt.value, ast.Constant)
            and isinstance(nxt.value.value, str)
        ):
            docs[stmt.target.id] = nxt.value.value.strip()
    return docs


def _dest(prefix: str, name: str) -> str:
    return f"{prefix}_{name}" if prefix else name


def _flag(prefix: str, f: dataclasses.Field) -> str:
    if "flag" in f.metadata:
        return f.metadata["flag"]
    name = f.name.replace("_", "-")
    return f"--{prefix}-{name}" if prefix else f"--{name}"


def add_config_arguments(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    cls: type,
    prefix: str | None = None,
    skip: tuple[str, ...] = (),
) -> None:
    """Add one ``--option`` per field of a config dataclass.

    Booleans become ``--x/--no-x``; ``Literal`` fields get ``choices``. Fields of other
    types (tuples, nested configs) keep their default and get no option.

    Args:
        parser: parser or argument group to extend.
        cls: the config dataclass.
        prefix: option prefix; defaults to ``PREFIXES[cls]`` or "".
        skip: field names to leave out (e.g. already provided by the caller).
    """
    prefix = PREFIXES.get(cls, "") if prefix is None else prefix
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        tp = hints[f.name]
        default = f.default if f.default is not dataclasses.MISSING else None
        kwargs: dict[str, Any] = {"dest": _dest(prefix, f.name), "default": default}
        help_text = docs.get(f.name, "")
        if tp is bool:
            kwargs["action"] = argparse.BooleanOptionalAction
        elif typing.get_origin(tp) is Literal:
            kwargs["choices"] = list(typing.get_args(tp))
            kwargs["type"] = type(typing.get_args(tp)[0])
        elif tp in (int, float, str):
            kwargs["type"] = tp
        else:
            continue
        kwargs["help"] = f"{help_text} (default: {default})" if help_text else f"(default: {default})"
        parser.add_argument(_flag(prefix, f), **kwargs)


def config_from_args(cls: type[T], args: argparse.Namespace, prefix: str | None = None, **overrides: Any) -> T:
    """Build a config dataclass back from parsed arguments.

    Args:
        cls: the config dataclass.
        args: the namespace from ``parser.parse_args``.
        prefix: the prefix used in :func:`add_config_arguments`.
        **overrides: field values that win over the arguments.

    Returns:
        The config; fields without an option keep their default.
    """
    prefix = PREFIXES.get(cls, "") if prefix is None else prefix
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        dest = _dest(prefix, f.name)
        if hasattr(args, dest) and getattr(args, dest) is not None:
            values[f.name] = getattr(args, dest)
    values.update(overrides)
    return cls(**values)


def config_from_dict(cls: type[T], data: dict[str, Any]) -> T:
    """Rebuild a config from ``dataclasses.asdict`` output, refusing unknown keys.

    Lists become tuples where the field default is a tuple (JSON and torch round
    trips turn tuples into lists).

    Args:
        cls: the config dataclass.
        data: its fields as a dict.

    Returns:
        The config.

    Raises:
        ValueError: on keys the dataclass does not have.
    """
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ValueError(f"{cls.__name__} has no field(s) {', '.join(unknown)}")
    values = dict(data)
    for name, value in values.items():
        if isinstance(value, list) and isinstance(names[name].default, tuple):
            values[name] = tuple(value)
    return cls(**values)
