"""Oracle and random policy on every bundled task, 100 seeds each.

Usage: python benchmarks/baselines.py [--episodes 100]
Writes results/baselines.json and results/baselines.md.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import browser_env
from trainers.evaluation.bench import machine
from trainers.evaluation.rollout import OraclePolicy, RandomPolicy, run_episodes


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    rows = []
    for task in browser_env.bundled_tasks():
        env = browser_env.make_env(task)
        try:
            o = run_episodes(env, OraclePolicy(), args.episodes, args.seed)
            r = run_episodes(env, RandomPolicy(), args.episodes, args.seed)
        finally:
            env.close()
        rows.append(
            {"task": task, "oracle": o["success_rate"], "oracle_steps": o["mean_steps"],
             "random": r["success_rate"], "random_reward": r["mean_reward"]}
        )
        print(rows[-1], flush=True)
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    summary = {"machine": machine(), "episodes": args.episodes, "rows": rows}
    (out / "baselines.json").write_text(json.dumps(summary, indent=1) + "\n")
    lines = [
        f"# Oracle and random policy, {args.episodes} episodes per task (seeds {args.seed}..)",
        "",
        "Command: `python benchmarks/baselines.py`. Each row: `qweb eval --task T --policy {oracle,random} --episodes "
        f"{args.episodes} --seed {args.seed} --json`.",
        "",
        "| task | oracle success | oracle mean steps | random success | random mean reward |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        cells = [r["task"], f"{r['oracle']:.2f}", f"{r['oracle_steps']:.1f}", f"{r['random']:.2f}", f"{r['random_reward']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    (out / "baselines.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
