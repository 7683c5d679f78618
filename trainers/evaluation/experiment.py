"""Run folders as the benchmark scripts use them: train (or continue), evaluate greedily, read the log.

Every script under ``benchmarks/`` that trains does the same three things: run ``qweb train``
into a folder, resuming it when a checkpoint is already there (so that a long run can be done
in pieces); evaluate the checkpoint greedily on held-out seeds; and read the run's own
``summary.json`` and ``metrics.jsonl`` for its step counts, wall-clock and time split.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any


class TrainingFailed(RuntimeError):
    """``qweb train`` exited with an error (its message is already printed)."""


def train_run(argv: list[str], out: str | Path) -> None:
    """``qweb train <argv> --out OUT``, with ``--resume`` when OUT already holds a checkpoint.

    Args:
        argv: the train arguments without ``--out`` (``["--task", T, "--steps", N, ...]``).
        out: the run folder.

    Raises:
        TrainingFailed: when training exits with an error.
    """
    from trainers.cli.main import main as qweb
    from trainers.run.spec import sets_from_flags

    out = Path(out)
    # The scripts that made the rows before presets pass config flags; they are preset keys now.
    argv, sets = sets_from_flags(list(argv))
    if (out / "checkpoint.pt").exists():
        # A resume reads the run from its checkpoint: only --steps (and the progress flag) go along.
        steps = argv[argv.index("--steps") + 1] if "--steps" in argv else None
        full = ["train", "--out", str(out), "--resume", "--no-progress", *(["--steps", steps] if steps else [])]
    else:
        full = ["train", *argv, "--out", str(out), *(x for s in sets for x in ("--set", s))]
    if qweb(full) != 0:
        raise TrainingFailed(f"qweb {' '.join(full)} failed")


def evaluate_greedy(env_id: str, checkpoint: str | Path, episodes: int, seed: int, avoid_loops: bool = False,
                    per_episode: bool = False, trace: bool = False, **env_kwargs: Any) -> dict[str, Any]:
    """Greedy success of a checkpoint on ``episodes`` seeds from ``seed`` (``qweb eval``'s JSON).

    Args:
        env_id: a registered gymnasium id (``browser_env.env_id(task)``).
        checkpoint: the ``checkpoint.pt`` to act with.
        episodes: how many episodes.
        seed: the first episode's seed (then seed + 1, ...).
        avoid_loops: never repeat an action in a page state (``qweb eval --avoid-loops``).
        per_episode: keep the per-episode rows (dropped by default).
        trace: the rows also list each step's action in words (``run_episodes``).
        **env_kwargs: more ``gymnasium.make`` arguments (the meta env's ``inet``); the pages
            are observed as the checkpoint's run observed them (its ``element_cap`` and
            ``label_names``) unless these say otherwise.
    """
    import gymnasium

    import browser_env  # noqa: F401 - registers the qweb/* ids
    from trainers.evaluation.policy import make_checkpoint_policy
    from trainers.evaluation.rollout import run_episodes

    policy = make_checkpoint_policy(checkpoint, avoid_loops=avoid_loops)
    env = gymnasium.make(env_id, **{**policy.page_kwargs(), **env_kwargs})
    try:
        result = {**run_episodes(env, policy, episodes, seed, trace=trace), "element_cap": env.unwrapped.element_cap,
                  "label_names": env.unwrapped.label_names}
    finally:
        env.close()
    return result if per_episode else {k: v for k, v in result.items() if k != "per_episode"}


def best_checkpoint(out: str | Path) -> tuple[Path, int] | None:
    """The run folder's best.pt (the best periodic evaluation's policy) and its step, or None."""
    from trainers.run.checkpoint import load_checkpoint
    from trainers.run.folder import BEST_NAME

    path = Path(out) / BEST_NAME
    if not path.exists():
        return None
    return path, int(load_checkpoint(path).counters["global_step"])


@dataclass(frozen=True)
class RunLog:
    """What a run folder says about its own run."""

    summary: dict[str, Any]
    """``summary.json``: steps, episodes, the last evaluation and the time split."""
    metrics: list[dict[str, Any]]
    """``metrics.jsonl``, one dict per line."""

    @property
    def wall_seconds(self) -> float:
        """Wall-clock of the whole run, resumed pieces included, as the trainer logged it."""
        return max((m.get("time/wall_seconds") or 0.0 for m in self.metrics), default=0.0)

    @property
    def time_share(self) -> dict[str, float]:
        """Each timed part's share of the timed wall-clock (env, encode, act, update, ...)."""
        split = self.summary.get("time", {})
        total = sum(split.values()) or 1.0
        return {k: round(v / total, 3) for k, v in split.items()}

    def first_reaching(self, target: float) -> dict[str, Any] | None:
        """The first training evaluation at or above ``target`` success: its step and wall-clock."""
        for m in self.metrics:
            if m.get("eval/success_rate") is not None and m["eval/success_rate"] >= target:
                return {"step": m["global_step"], "wall_seconds": m.get("time/wall_seconds")}
        return None


def read_run(out: str | Path) -> RunLog:
    """Read a run folder's ``summary.json`` and ``metrics.jsonl``.

    Raises:
        FileNotFoundError: when the folder holds no finished run.
    """
    out = Path(out)
    summary = json.loads((out / "summary.json").read_text())
    lines = (out / "metrics.jsonl").read_text().splitlines()
    return RunLog(summary, [json.loads(x) for x in lines if x.strip()])
