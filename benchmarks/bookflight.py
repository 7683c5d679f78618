"""QWeb variants on book-flight-form (the paper's book-flight figure), 200 held-out episodes each.

Usage: python benchmarks/bookflight.py --variant se-ar --steps 20000 [--runs runs/bookflight] [--out results]

Each variant is one run folder (``--resume``d when it exists, so a long run can be continued in
pieces) and one row of results/bookflight.md per variant and ``--extra``; the json keeps every row. A row is reproduced by

    qweb train --task book-flight-form --steps N --out runs/bookflight/V --seed 0 <flags of V>
    qweb eval --task book-flight-form --policy runs/bookflight/V/checkpoint.pt --episodes 200 --seed 10000000 --json
    (and the same with --avoid-loops: the greedy policy never repeats an action in a page state)

Every variant shares ``COMMON`` (the learner settings that made login-user learn, README);
the variant adds the paper's parts: SE shallow encoding, AR augmented reward, CI warm-start
curriculum, CG goal-simulation curriculum. "Steps to reach" is the first training evaluation
(20 held-out episodes, every --eval-interval steps) at or above the target, with its wall-clock.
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
COMMON = ["--min-word-count", "3", "--n-steps", "3", "--value-clip", "1", "--centered-heads", "--value-match",
          "--exploration-fraction", "0.5"]
VARIANTS = {
    "qweb": ("QWeb", [], 0),
    "se": ("QWeb+SE", ["--shallow"], 0),
    "ar": ("QWeb+AR", ["--augment-reward"], 0),
    "se-ar": ("QWeb+SE+AR", ["--shallow", "--augment-reward"], 100),
    "se-ci": ("QWeb+SE+CI", ["--shallow", "--curriculum", "warm-start"], 72),
    "se-cg": ("QWeb+SE+CG", ["--shallow", "--curriculum", "goal-sim"], 93),
}
"""Variant -> (name in the paper's figure, flags beyond COMMON, paper's success %)."""


def run_variant(variant: str, steps: int, runs: Path, extra: list[str]) -> dict:
    """Train (or continue) one variant to ``steps`` env steps and evaluate it greedily."""
    name, flags, paper = VARIANTS[variant]
    out = runs / variant
    train_run(["--task", TASK, "--steps", str(steps), "--seed", "0", "--no-progress", *COMMON, *flags, *extra], out)
    ckpt = out / "checkpoint.pt"
    ev = evaluate_greedy(env_id(TASK), ckpt, EVAL_EPISODES, EVAL_SEED)
    ev_loops = evaluate_greedy(env_id(TASK), ckpt, EVAL_EPISODES, EVAL_SEED, avoid_loops=True)
    best = None
    if (found := best_checkpoint(out)) is not None:  # the best periodic evaluation's policy (own seed block)
        path, step = found
        best = {"step": step,
                "success": evaluate_greedy(env_id(TASK), path, EVAL_EPISODES, EVAL_SEED)["success_rate"],
                "success_avoid_loops": evaluate_greedy(env_id(TASK), path, EVAL_EPISODES, EVAL_SEED,
                                                       avoid_loops=True)["success_rate"]}
    log = read_run(out)
    return {
        "variant": variant, "name": name, "flags": " ".join([*COMMON, *flags, *extra]), "extra": " ".join(extra),
        "steps": steps, "episodes": log.summary.get("episodes"), "success": ev["success_rate"],
        "mean_steps": ev["mean_steps"], "success_avoid_loops": ev_loops["success_rate"], "best": best,
        "train_seconds": round(log.wall_seconds, 1), "paper": paper,
        "reach_99": log.first_reaching(0.99), "reach_paper": log.first_reaching(paper / 100) if paper else None,
        "time": log.summary.get("time", {}), "time_share": log.time_share,
    }


def write_table(rows: list[dict], out: Path) -> None:
    """results/bookflight.md from every stored row."""
    order = list(VARIANTS)
    rows = sorted(rows, key=lambda r: (order.index(r["variant"]), r.get("extra", "")))
    lines = [
        f"# QWeb variants on book-flight-form: greedy success on {EVAL_EPISODES} held-out episodes ({machine()})",
        "",
        "Reproduce a row: `python benchmarks/bookflight.py --variant V --steps N` (trains runs/bookflight/V, "
        "resuming it if present, then evaluates seeds 10000000..10000199). Shared flags: `" + " ".join(COMMON) + "`.",
        "",
        "| variant | flags beyond shared | env steps | episodes | train wall-clock (s) | success % | "
        "success % with --avoid-loops | best.pt success % (with loops; its step) | paper % | "
        "first eval >= 99% (step, s) | browser / encode / act / update share |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        flags = " ".join([*VARIANTS[r["variant"]][1], *r.get("extra", "").split()]) or "(none)"
        best = r.get("best")
        best_text = (f"{100 * best['success']:.1f} ({100 * best['success_avoid_loops']:.1f}; {best['step']})"
                     if best else "")
        reach = r.get("reach_99")
        reach_text = f"{reach['step']}, {reach['wall_seconds']:.0f}" if reach else "not reached"
        share = r.get("time_share", {})
        loops = f"{100 * r['success_avoid_loops']:.1f}" if r.get("success_avoid_loops") is not None else ""
        split = " / ".join(f"{100 * share.get(k, 0):.0f}%" for k in ("env", "encode", "act", "update"))
        lines.append(f"| {r['name']} | {flags} | {r['steps']} | {r['episodes']} | {r['train_seconds']} | "
                     f"{100 * r['success']:.1f} | {loops} | {best_text} | {r['paper']} | {reach_text} | {split} |")
    lines += ["", "best.pt is the policy of the run's best periodic evaluation (20 episodes on a seed block of its "
              "own, trainers/dqn/trainer.py), tested here on the same 200 held-out seeds as the final checkpoint.",
              "", "Time shares are of the run's timed wall-clock (browser steps and resets, observation encoding, "
              "action selection, network updates; checkpoints and evaluations make up the rest)."]
    (out / "bookflight.md").write_text("\n".join(lines) + "\n")


def main() -> None:
    """Run one variant and rewrite the results table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variant", choices=list(VARIANTS), required=True)
    ap.add_argument("--steps", type=int, required=True, help="env steps in total (a resumed run continues to this)")
    ap.add_argument("--runs", default="runs/bookflight")
    ap.add_argument("--out", default="results")
    ap.add_argument("--extra", default="", help="more qweb train flags, comma-separated (recorded in the row)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    extra = [x for x in args.extra.split(",") if x]
    row = run_variant(args.variant, args.steps, Path(args.runs), extra)
    store = out / "bookflight.json"
    rows = json.loads(store.read_text())["rows"] if store.exists() else []
    same = lambda r: (r["variant"], r.get("extra", "")) == (row["variant"], row["extra"])  # noqa: E731
    rows = [r for r in rows if not same(r)] + [row]
    store.write_text(json.dumps({"machine": machine(), "rows": rows}, indent=1) + "\n")
    write_table(rows, out)
    print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
