"""Training configuration: frozen dataclasses, one per preset table.

Field names follow Stable-Baselines3 (``learning_starts``, ``target_update_interval``,
``exploration_final_eps``, ...). Every field carries a one-line docstring (the string
literal right below it); ``qweb config show`` prints it beside each key (:func:`describe_field`),
so the keys a user can ``--set`` and their meaning cannot drift apart. The whole config is
saved in every checkpoint as ``dataclasses.asdict``.

Every numeric field carries its range in its metadata (:func:`bounded`: ``ge``, ``gt``, ``le``),
and each config's ``__post_init__`` checks it (:func:`check_ranges`), so a value out of range
is refused alike from the CLI, the Python API or a checkpoint, before anything starts.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import inspect
import math
import textwrap
import typing
from dataclasses import dataclass, field
from typing import Any, Literal, TypeVar

from trainers.run.seeding import MAX_RUN_SEED

T = TypeVar("T")


def bounded(default: Any, *, ge: float | None = None, gt: float | None = None, le: float | None = None,
            **metadata: Any) -> Any:
    """A dataclass field whose value must be finite and within the given bounds (``check_ranges``)."""
    bounds = {k: v for k, v in (("ge", ge), ("gt", gt), ("le", le)) if v is not None}
    return field(default=default, metadata={**metadata, **bounds})


def describe_range(ge: float | None = None, gt: float | None = None, le: float | None = None) -> str:
    """``within [0, 1]``, ``at least 1``, ``above 0``, ... (the words of a refusal and of ``--help``)."""
    if le is not None and (ge is not None or gt is not None):
        return f"within [{ge}, {le}]" if ge is not None else f"within ({gt}, {le}]"
    if ge is not None:
        return f"at least {ge}"
    if gt is not None:
        return f"above {gt}"
    return f"at most {le}" if le is not None else "a finite number"


def in_range(value: Any, ge: float | None = None, gt: float | None = None, le: float | None = None) -> bool:
    """Whether ``value`` is a finite number within the bounds (NaN never is)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return False
    return (ge is None or value >= ge) and (gt is None or value > gt) and (le is None or value <= le)


def check_ranges(config: Any) -> None:
    """Refuse a field of ``config`` outside the range its metadata gives (an int field must hold an int).

    Raises:
        ValueError: one line naming the config, the field, its range, the value and the option.
    """
    label = type(config).__name__.removesuffix("Config").lower()
    prefix = PREFIXES.get(type(config), "")
    hints = typing.get_type_hints(type(config))
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if typing.get_origin(hints[f.name]) is Literal and value not in typing.get_args(hints[f.name]):
            choices = ", ".join(map(str, typing.get_args(hints[f.name])))
            raise ValueError(f"{label} {f.name} must be one of {choices}, not {value!r} ({_flag(prefix, f)})")
        if hints[f.name] is bool and not isinstance(value, bool):
            raise ValueError(f"{label} {f.name} must be true or false, not {value!r} ({_flag(prefix, f)})")
        bounds = {k: f.metadata[k] for k in ("ge", "gt", "le") if k in f.metadata}
        if not bounds:
            continue
        value = getattr(config, f.name)
        if f.type in ("int", int) and (isinstance(value, bool) or not isinstance(value, int)):
            raise ValueError(f"{label} {f.name} must be an integer, not {value!r} ({_flag(prefix, f)})")
        if not in_range(value, **bounds):
            raise ValueError(f"{label} {f.name} must be {describe_range(**bounds)}, not {value!r} ({_flag(prefix, f)})")


@dataclass(frozen=True)
class DQNConfig:
    """Hyper-parameters of the DQN learner (paper Algorithm 2, SB3 names)."""

    learning_rate: float = bounded(1e-3, gt=0, le=1)
    """Adam step size."""
    final_learning_rate: float = bounded(0.0, ge=0, le=1)
    """Step size a linear decay from lr_decay_start reaches (0 = constant learning_rate)."""
    lr_decay_start: int = bounded(0, ge=0)
    """Env step where the decay to final_learning_rate begins."""
    lr_decay_steps: int = bounded(0, ge=0)
    """Steps the decay lasts before the step size holds (0: until the run's --steps; a resume keeps past rates)."""
    lr_corners: str = ""
    """After the decay, STEP:RATE corners (comma or space apart) the step size runs through linearly, then holds."""
    buffer_size: int = bounded(25_000, ge=1, le=2_000_000)
    """Replay buffer capacity in transitions (the paper's 25000)."""
    learning_starts: int = bounded(200, ge=0)
    """Env steps collected before the first gradient step."""
    batch_size: int = bounded(32, ge=1, le=65_536)
    """Transitions per gradient step."""
    gamma: float = bounded(0.9, ge=0, le=1)
    """Discount factor of the TD target (0.9 widens the gap between the right action and a no-op)."""
    n_steps: int = bounded(1, ge=1, le=1000)
    """Steps per return in the TD target (1 = one-step DQN as in the paper)."""
    value_clip: float = bounded(0.0, ge=0)
    """Clamp bootstrapped next values to [-value_clip, value_clip] (0 = off; 1 bounds them by the +1 success reward)."""
    train_freq: int = bounded(1, ge=1)
    """Env steps between two rounds of gradient steps."""
    gradient_steps: int = bounded(1, ge=1, le=1000)
    """Gradient steps per round."""
    target_update_interval: int = bounded(1, ge=1)
    """Env steps between target network syncs."""
    tau: float = bounded(0.01, gt=0, le=1)
    """Polyak coefficient of the target sync (1.0 = hard copy)."""
    max_grad_norm: float = bounded(10.0, gt=0)
    """Gradient clipping threshold (global L2 norm)."""
    exploration: Literal["epsilon", "softmax"] = "epsilon"
    """Behaviour policy: sample from the Q distribution (Algorithm 2) or epsilon-greedy."""
    exploration_initial_eps: float = bounded(1.0, ge=0, le=1)
    """Epsilon at step 0 (epsilon mode)."""
    exploration_final_eps: float = bounded(0.05, ge=0, le=1)
    """Epsilon after the decay (epsilon mode)."""
    exploration_fraction: float = bounded(0.3, ge=0)
    """Share of the run over which epsilon decays linearly (of the --steps it was started with; a resume keeps it)."""
    exploration_steps: int = bounded(0, ge=0)
    """Env steps over which epsilon decays linearly, absolute (0: exploration_fraction of the run's first --steps)."""
    temperature: float = bounded(1.0, gt=0)
    """Softmax temperature of the behaviour policy (softmax mode)."""
    explore_matches: float = bounded(0.0, ge=0, le=1000)
    """Epsilon mode: random actions favour what the instruction names, each weighted 1 + this x its match (0: uniform)."""
    explore_uniform: float = bounded(0.0, ge=0, le=1)
    """With explore_matches, this share of the random actions is drawn uniformly still (a Submit no field names)."""
    greedy: Literal["composite", "hierarchical"] = "composite"
    """Greedy action: argmax of the composite Q (what the max target assumes) or level by level (paper section 3)."""
    avoid_noops: bool = False
    """Never repeat, within an episode, an action that left the page unchanged in the same state (acting only)."""
    avoid_loops: bool = False
    """Never take, within an episode, an action already taken in the same page state (acting only; implies avoid_noops)."""
    double_q: bool = True
    """Pick next actions with the online net, value them with the target net."""
    overlap_updates: bool = False
    """Run each batch's updates in a second thread while the next env step runs (acting one batch of updates behind)."""
    eval_interval: int = bounded(1000, ge=0)
    """Env steps between greedy evaluations (0 = only at the end)."""
    eval_episodes: int = bounded(20, ge=1, le=100_000)
    """Held-out episodes per evaluation."""
    stop_success: float = bounded(0.0, ge=0, le=1)
    """Stop early once stop_evals evaluations in a row reach this validation success (0 = run to the end)."""
    stop_evals: int = bounded(2, ge=1, le=1000)
    """Evaluations in a row at stop_success or above that end the run early."""
    stop_start: int = bounded(0, ge=0)
    """Env step from which evaluations count toward stop_success (0: from the first)."""
    checkpoint_interval: int = bounded(1000, ge=0)
    """Env steps between checkpoints (written at the next episode end)."""
    log_interval: int = bounded(100, ge=1)
    """Env steps between metric lines."""
    seed: int = bounded(0, ge=0, le=MAX_RUN_SEED - 1)
    """Run seed: training seeds, network init, exploration and replay sampling."""
    torch_threads: int = bounded(1, ge=1, le=256)
    """Intra-op threads of torch; 1 is far faster for this small net next to a browser."""
    num_envs: int = bounded(1, ge=1, le=64)
    """Pages stepped together in one browser while collecting (one batched forward pass acts for all)."""

    def __post_init__(self) -> None:
        """Refuse values out of range, a malformed lr_corners, and a start of learning before any transition."""
        check_ranges(self)
        lr_corners(self)  # a malformed --lr-corners is refused before any training starts
        # The first update samples the buffer: it must hold a transition by then, and an n-step
        # transition of env 0 is stored at the global step (n_steps - 1) * num_envs + 1 at the latest.
        first = (self.n_steps - 1) * self.num_envs + 1
        if max(self.learning_starts, 1) < first:
            raise ValueError(f"dqn learning_starts must be at least (n_steps - 1) * num_envs + 1 = {first}, not "
                             f"{self.learning_starts} (--learning-starts): the replay buffer is empty before that")


@functools.lru_cache(maxsize=16)
def lr_corners(config: DQNConfig) -> tuple[tuple[int, float], ...]:
    """The ``lr_corners`` of a config as (step, rate) pairs (parsed once per config).

    Raises:
        ValueError: a malformed list, steps not increasing after the decay's end, a rate not
            above 0, or corners without a decay of fixed length to follow.
    """
    if not config.lr_corners.strip():
        return ()
    try:
        items = config.lr_corners.replace(",", " ").split()
        corners = tuple((int(a), float(b)) for a, b in (item.split(":") for item in items))
    except ValueError:
        raise ValueError(f"--lr-corners {config.lr_corners!r}: expected STEP:RATE items apart by commas or spaces") from None
    if config.final_learning_rate <= 0 or config.lr_decay_steps <= 0:
        raise ValueError("--lr-corners follow the decay: give --final-learning-rate and --lr-decay-steps too")
    steps = [config.lr_decay_start + config.lr_decay_steps] + [c[0] for c in corners]
    if any(b <= a for a, b in zip(steps, steps[1:], strict=False)) or any(r <= 0 for _, r in corners):
        raise ValueError(f"--lr-corners {config.lr_corners!r}: steps must rise after the decay's end "
                         f"({steps[0]}) and rates be above 0")
    return corners



@dataclass(frozen=True)
class RewardConfig:
    """Potential-based reward augmentation (paper section 4.2)."""

    augment: bool = field(default=False, metadata={"flag": "--augment-reward"})
    """Add gamma * (potential' - potential) to every step's reward."""
    gamma: float = bounded(0.9, ge=0, le=1)
    """Scale of the potential difference; keep it equal to the DQN gamma (Ng et al. 1999)."""

    def __post_init__(self) -> None:
        """Refuse values out of range."""
        check_ranges(self)


@dataclass(frozen=True)
class CurriculumConfig:
    """Curriculum learning (paper section 4.3)."""

    kind: Literal["none", "warm-start", "goal-sim"] = field(default="none", metadata={"flag": "--curriculum"})
    """none, warm-start (Algorithm 1) or goal-sim (goal simulation)."""
    initial_p: float = bounded(0.85, ge=0, le=1)
    """Warm-start: probability that the oracle pre-solves each goal item at step 0."""
    decay_steps: int = bounded(5000, ge=0)
    """Env steps over which p decays to 0 (warm-start) or K grows to all goal items (goal-sim)."""
    p_decay: Literal["linear", "geometric"] = "linear"
    """Warm-start: p falls linearly, or by a constant factor per env step (Algorithm 1) to final_p."""
    final_p: float = bounded(0.05, ge=0, le=1)
    """Warm-start, geometric decay: p at decay_steps, after which p is 0 (the original task)."""
    subgoal_instruction: Literal["subset", "full"] = "subset"
    """Goal-sim: the agent sees the sub-goal's instruction fields only (subset) or all (full)."""
    mix_share: float = bounded(0.0, ge=0, le=1)
    """Share of episodes from mix_start on that keep the curriculum at a level drawn uniformly."""
    mix_start: int = bounded(0, ge=0)
    """Env step from which mix_share applies; 0: where the ramp ends (decay_steps)."""

    def __post_init__(self) -> None:
        """Refuse values out of range, and a geometric decay that cannot reach final_p."""
        check_ranges(self)
        if self.p_decay == "geometric" and not 0.0 < self.final_p <= self.initial_p:
            raise ValueError(f"curriculum final_p must be within (0, initial_p={self.initial_p}] for the "
                             f"geometric decay, not {self.final_p}")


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


def _flag(prefix: str, f: dataclasses.Field) -> str:
    if "flag" in f.metadata:
        return f.metadata["flag"]
    name = f.name.replace("_", "-")
    return f"--{prefix}-{name}" if prefix else f"--{name}"


def describe_field(cls: type, name: str) -> str:
    """A field's one-line docstring and its range, for ``qweb config show`` (``"Polyak ... (within (0, 1])"``)."""
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    bounds = {k: f.metadata[k] for k in ("ge", "gt", "le") if k in f.metadata}
    doc = field_docs(cls).get(name, "")
    return f"{doc} ({describe_range(**bounds)})" if bounds else doc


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
