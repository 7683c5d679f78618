"""Options of a Ray run and the checks made before anything starts (no Ray import at module level)."""

from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass
from typing import Any

from trainers.run.config import CurriculumConfig

RAY_EXTRA_HINT = "pip install 'qweb[ray]'"
"""How a user gets Ray, named in the refusal when it is missing."""


@dataclass(frozen=True)
class RayConfig:
    """How a run is spread over Ray actors (``qweb train --ray``)."""

    address: str | None = None
    """Cluster to join (``auto``, ``HOST:PORT``); None starts a local Ray instance."""
    num_actors: int = 2
    """Rollout actors, each with its own browser."""
    envs_per_actor: int = 1
    """Pages per actor's browser (``gymnasium.make_vec``)."""
    batch_steps: int = 50
    """Env steps (summed over an actor's pages) per batch an actor sends."""
    sync_interval: int = 20
    """Learner updates between two policy snapshots put in the object store."""
    eps_base: float = 0.4
    """Ape-X epsilon base: actor i explores with base ** (1 + eps_alpha * i / (N - 1))."""
    eps_anneal: bool = True
    """The base is the preset's annealed epsilon while it is above eps_base (then eps_base); False: eps_base always."""
    eps_alpha: float = 7.0
    """Ape-X epsilon spread exponent."""
    actor_cpus: float = 1.0
    """CPUs Ray reserves per actor (below 1 packs more actors on a core)."""
    max_restarts: int = 10
    """Restarts Ray gives each actor whose process or browser dies (-1: without end)."""
    local_cpus: int | None = None
    """CPUs of a local instance (None: enough for every actor, at least the machine's)."""

    def __post_init__(self) -> None:
        """Refuse impossible values by name."""
        for name in ("num_actors", "envs_per_actor", "batch_steps", "sync_interval"):
            if getattr(self, name) < 1:
                raise ValueError(f"--ray: {name.replace('_', '-')} must be at least 1, not {getattr(self, name)}")
        if not 0.0 <= self.eps_base <= 1.0:
            raise ValueError(f"--ray: eps_base must be within [0, 1], not {self.eps_base}")

    def actor_eps(self, i: int, annealed: float = 0.0) -> float:
        """Actor ``i``'s epsilon (Horgan et al. 2018, Ape-X, section 4.1); one actor takes the base.

        Args:
            i: the actor.
            annealed: the preset's epsilon at the current step (``schedules.exploration_eps``); with
                ``eps_anneal`` the base is the larger of it and ``eps_base``, so early on every
                actor explores as the one-process run does and the spread opens as it decays.
        """
        base = max(self.eps_base, annealed) if self.eps_anneal else self.eps_base
        if self.num_actors == 1:
            return float(base)
        return float(base ** (1.0 + self.eps_alpha * i / (self.num_actors - 1)))

    def episode_index(self, base: int, actor: int, slot: int) -> int:
        """Training episode index of ``actor``'s ``slot``-th episode: actors take disjoint strides of the block."""
        return base + actor + self.num_actors * slot

    def as_dict(self) -> dict[str, Any]:
        """Plain values, saved in the checkpoint."""
        return dataclasses.asdict(self)


def import_ray() -> Any:
    """The ``ray`` module, or a one-line ValueError naming the extra when it is not installed."""
    try:
        return importlib.import_module("ray")
    except ImportError:
        raise ValueError(f"--ray needs Ray, which is not installed: {RAY_EXTRA_HINT}") from None


def refuse_unsupported(trainer: str, curriculum: CurriculumConfig) -> None:
    """Refuse, by name, the trainers this first version does not run on Ray.

    The curricula draw each episode's level from the run's step, which an actor only knows
    late, and MetaQWeb needs an INET in every actor; both stay single-process for now.
    """
    if trainer == "meta":
        raise ValueError("--ray: the MetaQWeb trainer (--trainer meta) does not run on Ray yet; train it without --ray")
    if curriculum.kind != "none":
        raise ValueError(f"--ray: the {curriculum.kind} curriculum does not run on Ray yet; train it without --ray")


def ray_config_from(args: Any, spec: Any | None) -> RayConfig | None:
    """The ``qweb train`` flags' RayConfig (None without ``--ray``), refused in one line before the folder is touched.

    Args:
        args: the parsed ``qweb train`` arguments.
        spec: the new run's ``TrainSpec`` (None on ``--resume``: its trainer is checked once read back).
    """
    if not getattr(args, "ray", False):
        return None
    import_ray()
    if spec is not None:
        refuse_unsupported(spec.trainer, spec.configs["curriculum"])
    return RayConfig(address=args.ray_address, num_actors=args.num_actors, envs_per_actor=args.envs_per_actor)
