"""The learning-curve picture of a run, drawn from its ``metrics.jsonl``."""

from __future__ import annotations

import logging
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - the backend must be chosen first

from trainers.run.metrics import read_metrics  # noqa: E402

logger = logging.getLogger(__name__)


def _series(lines: list[dict], key: str) -> tuple[list[int], list[float]]:
    pts = [(line["global_step"], line[key]) for line in lines if line.get(key) is not None]
    return [p[0] for p in pts], [p[1] for p in pts]


def _panel(ax, lines: list[dict], ylabel: str, keys: tuple[str, str]) -> None:  # noqa: ANN001 - a matplotlib Axes
    """One panel: the training episodes' running mean (``keys[0]``) and the greedy evaluations (``keys[1]``)."""
    for key, label, style in ((keys[0], "training episodes (last 100)", "-"), (keys[1], "greedy, validation block", "o-")):
        xs, ys = _series(lines, key)
        if xs:
            ax.plot(xs, ys, style, label=label, markersize=3)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)


def plot_learning_curve(metrics_path: str | os.PathLike, png_path: str | os.PathLike, title: str) -> None:
    """Draw success rate and episode reward against env steps, wall-clock on the top axis.

    Args:
        metrics_path: the run's ``metrics.jsonl``.
        png_path: where to write the PNG (atomically).
        title: figure title (task and options).
    """
    lines = read_metrics(metrics_path)
    fig, (ax_s, ax_r) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    _panel(ax_s, lines, "success rate", ("rollout/success_rate", "eval/success_rate"))
    ax_s.set_ylim(-0.05, 1.05)
    _panel(ax_r, lines, "episode reward", ("rollout/ep_reward", "eval/mean_reward"))
    ax_r.set_xlabel("env steps")
    xs, walls = _series(lines, "time/wall_seconds")
    if len(xs) >= 2 and xs[-1] > xs[0]:
        # Wall-clock is close to linear in steps; the top axis maps steps to minutes.
        rate = (walls[-1] - walls[0]) / (xs[-1] - xs[0])
        offset = walls[0] - rate * xs[0]
        top = ax_s.secondary_xaxis(
            "top", functions=(lambda s: (offset + rate * s) / 60, lambda m: (m * 60 - offset) / max(rate, 1e-9))
        )
        top.set_xlabel("wall-clock (minutes)")
        title = f"{title} — {walls[-1] / 60:.1f} min"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    png_path = Path(png_path)
    tmp = png_path.with_name(png_path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    os.replace(tmp, png_path)
    logger.debug("wrote %s", png_path)
