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


def plot_learning_curve(metrics_path: str | os.PathLike, png_path: str | os.PathLike, title: str) -> None:
    """Draw success rate and episode reward against env steps, wall-clock on the top axis.

    Args:
        metrics_path: the run's ``metrics.jsonl``.
        png_path: where to write the PNG (atomically).
        title: figure title (task and options).
    """
    lines = read_metrics(metrics_path)
    fig, (ax_s, ax_r) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for key, label, style in (
        ("rollout/success_rate", "training episodes (last 100)", "-"),
        ("eval/success_rate", "greedy, held-out seeds", "o-"),
    ):
        xs, ys = _series(lines, key)
        if xs:
            ax_s.plot(xs, ys, style, label=label, markersize=3)
    ax_s.set_ylabel("success rate")
    ax_s.set_ylim(-0.05, 1.05)
    ax_s.grid(alpha=0.3)
    ax_s.legend(loc="lower right", fontsize=8)
    for key, label, style in (
        ("rollout/ep_reward", "training episodes (last 100)", "-"),
        ("eval/mean_reward", "greedy, held-out seeds", "o-"),
    ):
        xs, ys = _series(lines, key)
        if xs:
            ax_r.plot(xs, ys, style, label=label, markersize=3)
    ax_r.set_ylabel("episode reward")
    ax_r.set_xlabel("env steps")
    ax_r.grid(alpha=0.3)
    ax_r.legend(loc="lower right", fontsize=8)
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
