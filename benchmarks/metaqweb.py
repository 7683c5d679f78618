"""MetaQWeb on book-flight-form: QWeb trained only on RRND + INET tasks, tested on both (paper Figure 5).

Usage: python benchmarks/metaqweb.py --inet runs/bench-inet/inet/checkpoint.pt --steps 30000
    [--runs runs/metaqweb] [--out results] [--extra=--flag,value,...]

Trains (or, when the run folder has a checkpoint, continues) with

    qweb train --trainer meta --inet INET --task book-flight-form --steps N --out runs/metaqweb --seed 0 <FLAGS>

then evaluates the greedy policy on 200 held-out seeds (10000000..10000199) of the meta env
(INET-generated instructions, judged against RRND's goal) and of the original environment
(the page's own instructions and success). No oracle is used on this path. Writes
results/metaqweb.json and results/metaqweb.md.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from browser_env import env_id
from trainers.evaluation.bench import machine
from trainers.evaluation.experiment import best_checkpoint, evaluate_greedy, read_run, train_run

TASK = "book-flight-form"
EVAL_SEED = 10_000_000
EVAL_EPISODES = 200
FLAGS = ["--shallow", "--min-word-count", "3", "--n-steps", "3", "--value-clip", "1", "--centered-heads",
         "--value-match", "--exploration-fraction", "0.5", "--avoid-noops"]
"""QWeb+SE with the learner settings of benchmarks/bookflight.py (the dense reward is always on)."""


def main() -> None:
    """Train, evaluate on both envs, write the results."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--inet", required=True, help="INET checkpoint (qweb train-inet)")
    ap.add_argument("--steps", type=int, required=True)
    ap.add_argument("--runs", default="runs/metaqweb")
    ap.add_argument("--out", default="results")
    ap.add_argument("--extra", default="", help="more qweb train flags, comma-separated")
    args = ap.parse_args()
    run = Path(args.runs)
    extra = [x for x in args.extra.split(",") if x]
    train_run(["--trainer", "meta", "--inet", args.inet, "--task", TASK, "--steps", str(args.steps), "--seed", "0",
               "--no-progress", *FLAGS, *extra], run)
    import trainers.meta.trainer  # noqa: F401 - registers qweb/meta.<task>-v0
    from trainers.meta.inet_trainer import load_inet
    from trainers.meta.trainer import meta_task

    ckpt = run / "checkpoint.pt"
    inet = load_inet(args.inet).instructor
    meta_id, original_id = env_id(meta_task(TASK)), env_id(TASK)
    meta = evaluate_greedy(meta_id, ckpt, EVAL_EPISODES, EVAL_SEED, inet=inet)
    original = evaluate_greedy(original_id, ckpt, EVAL_EPISODES, EVAL_SEED)
    meta_loops = evaluate_greedy(meta_id, ckpt, EVAL_EPISODES, EVAL_SEED, avoid_loops=True, inet=inet)
    original_loops = evaluate_greedy(original_id, ckpt, EVAL_EPISODES, EVAL_SEED, avoid_loops=True)
    best = None
    if (found := best_checkpoint(run)) is not None:  # chosen on INET's tasks of the periodic evaluations
        best_ckpt, step = found
        best = {"step": step,
                "meta_success": evaluate_greedy(meta_id, best_ckpt, EVAL_EPISODES, EVAL_SEED, inet=inet)["success_rate"],
                "original_success": evaluate_greedy(original_id, best_ckpt, EVAL_EPISODES, EVAL_SEED)["success_rate"]}
    log = read_run(run)
    row = {"steps": args.steps, "episodes": log.summary.get("episodes"), "train_seconds": round(log.wall_seconds, 1),
           "flags": " ".join([*FLAGS, *extra]), "inet": args.inet, "meta_success": meta["success_rate"],
           "original_success": original["success_rate"],
           "meta_success_avoid_loops": meta_loops["success_rate"],
           "original_success_avoid_loops": original_loops["success_rate"], "meta_mean_steps": meta["mean_steps"],
           "original_mean_steps": original["mean_steps"], "best": best, "time": log.summary.get("time", {})}
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    (out / "metaqweb.json").write_text(json.dumps({"machine": machine(), "row": row}, indent=1) + "\n")
    lines = [
        f"# MetaQWeb on book-flight-form ({machine()})",
        "",
        f"Reproduce: `python benchmarks/metaqweb.py --inet {args.inet} --steps {args.steps}"
        + (f" --extra={','.join(extra)}" if extra else "") + "` (INET from `python benchmarks/inet_bookflight.py`, "
        "results/inet.md). QWeb trains only on tasks made by RRND (goal) and the frozen INET (instruction), "
        "with the dense potential reward of the RRND goal; no oracle, no page instruction, no page reward.",
        "",
        f"Flags: `{row['flags']}`. Greedy success on {EVAL_EPISODES} held-out seeds.",
        "",
        "| tested on | success % | mean steps | success % with --avoid-loops | paper % |",
        "|---|---|---|---|---|",
        f"| INET-generated instructions (meta env) | {100 * meta['success_rate']:.1f} | {meta['mean_steps']:.2f} | "
        f"{100 * meta_loops['success_rate']:.1f} | 96 |",
        f"| original environment | {100 * original['success_rate']:.1f} | {original['mean_steps']:.2f} | "
        f"{100 * original_loops['success_rate']:.1f} | 99 |",
        "",
        *([f"best.pt (the policy of the best periodic evaluation on INET's tasks, step {best['step']}; the "
           "choice sees neither the original environment nor these test seeds): "
           f"{100 * best['meta_success']:.1f}% on INET-generated instructions, "
           f"{100 * best['original_success']:.1f}% on the original environment.", ""] if best else []),
        f"Training: {args.steps} env steps, {row['episodes']} episodes, {row['train_seconds']} s wall-clock.",
    ]
    (out / "metaqweb.md").write_text("\n".join(lines) + "\n")
    print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
