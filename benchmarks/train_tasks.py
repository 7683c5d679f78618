"""Train plain QWeb on MiniWoB-style tasks and evaluate each on 100 held-out episodes.

Usage: python benchmarks/train_tasks.py --tasks click-button:2000 login-user:4000 [--out results]
Each row is reproduced by:
    qweb train --task T --steps N --out runs/T --seed 0 [extra]
    qweb eval --task T --policy runs/T/checkpoint.pt --episodes 100 --seed 10000000 --json
    (the same with --avoid-loops, and with runs/T/best.pt, the policy of the run's best periodic evaluation)
Results are appended to results/qweb_tasks.json and rewritten into results/qweb_tasks.md.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from browser_env import env_id
from trainers.evaluation.bench import machine
from trainers.evaluation.experiment import best_checkpoint, evaluate_greedy, read_run, train_run

PAPER_QWEB = {
    "click-button": 100, "click-collapsible": 100, "click-dialog": 100, "click-link": 100, "click-tab": 100,
    "enter-text-dynamic": 100, "enter-password": 100, "login-user": 100, "navigate-tree": 100, "enter-date": 100,
    "choose-list": 26, "click-pie": 100, "social-media-all": 100,
}
EVAL_SEED = 10_000_000


def run_row(task: str, steps: int, extra: list[str], runs: Path) -> dict:
    """Train (or continue) one task and evaluate it greedily on 100 held-out episodes."""
    out = runs / task
    train_run(["--task", task, "--steps", str(steps), "--seed", "0", "--no-progress", *extra], out)
    ev = evaluate_greedy(env_id(task), out / "checkpoint.pt", 100, EVAL_SEED)
    loops = evaluate_greedy(env_id(task), out / "checkpoint.pt", 100, EVAL_SEED, avoid_loops=True)
    best = None
    if (found := best_checkpoint(out)) is not None:  # the best periodic evaluation's policy (own seed block)
        best = {"step": found[1], "success": evaluate_greedy(env_id(task), found[0], 100, EVAL_SEED)["success_rate"]}
    log = read_run(out)
    return {"task": task, "steps": steps, "extra": " ".join(extra), "success": ev["success_rate"],
            "success_avoid_loops": loops["success_rate"], "mean_reward": ev["mean_reward"], "best": best,
            "train_seconds": round(log.wall_seconds, 1),
            "time": log.summary.get("time", {}), "paper_qweb": PAPER_QWEB.get(task)}


def write_table(rows: list[dict], out: Path) -> None:
    lines = [
        f"# QWeb (no demonstrations) on our task pages: greedy success on 100 held-out episodes ({machine()})",
        "",
        "Seeds: training from 0 upward, evaluation 10000000..10000099. Command per row: "
        "`qweb train --task T --steps N --out runs/T --seed 0 [options]`, then "
        "`qweb eval --task T --policy runs/T/checkpoint.pt --episodes 100 --seed 10000000 --json`.",
        "",
        "| task | options | env steps | train wall-clock (s) | success % | with --avoid-loops % | "
        "best.pt success % (its step) | paper QWeb % |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        best = r.get("best")
        best_text = f"{100 * best['success']:.0f} ({best['step']})" if best else ""
        loops = f"{100 * r['success_avoid_loops']:.0f}" if r.get("success_avoid_loops") is not None else ""
        lines.append(f"| {r['task']} | {r['extra'] or '(plain QWeb)'} | {r['steps']} | {r['train_seconds']} | "
                     f"{100 * r['success']:.0f} | {loops} | {best_text} | {r['paper_qweb']} |")
    lines += ["", "With --avoid-loops: the same checkpoint and seeds, the greedy policy never repeating an action in a "
              "page state it has acted in (`qweb eval --avoid-loops`); blank for rows made before the column existed.",
              "", "best.pt: the policy of the run's best periodic evaluation (20 episodes on a seed block of its own, "
              "trainers/dqn/trainer.py), tested on the same 100 held-out seeds; blank for runs made before best.pt existed."]
    (out / "qweb_tasks.md").write_text("\n".join(lines) + "\n")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="+", required=True, help="TASK:STEPS, optionally TASK:STEPS:--shallow,...")
    ap.add_argument("--out", default="results")
    ap.add_argument("--runs", default="runs/tasks")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    store = out / "qweb_tasks.json"
    for item in args.tasks:
        task, steps, *rest = item.split(":")
        extra = rest[0].split(",") if rest else []
        row = run_row(task, int(steps), extra, Path(args.runs))
        # Read the table again: another run writing into the same --out may have added rows meanwhile.
        rows = json.loads(store.read_text())["rows"] if store.exists() else []
        rows = [r for r in rows if not (r["task"] == task and r["extra"] == row["extra"])] + [row]
        store.write_text(json.dumps({"machine": machine(), "rows": rows}, indent=1) + "\n")
        write_table(rows, out)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
