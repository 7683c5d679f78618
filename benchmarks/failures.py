"""Where a greedy checkpoint fails: its failed held-out episodes, sorted by how they failed.

Usage: python benchmarks/failures.py --policy CKPT --task T --name NAME [--episodes 200]
       [--seed 10000000] [--inet INET_CKPT] [--avoid-loops] [--out results/failures]

Runs ``qweb eval``'s greedy episodes (``trainers.evaluation.experiment.evaluate_greedy``) and sorts every
failure into one of three kinds, from the episode's own counters:

- "every goal item held, never submitted": the step limit ended it after all of the goal
  items had held at once (``potential_max`` 1), so the policy had the form right and did not
  finish it;
- "ran out of steps, goal items missing": the step limit ended it below the whole goal;
- "ended early, goal not held": the page ended it (a submit, a wrong final click) without
  the goal.

With ``--inet`` the episodes are MetaQWeb's INET-generated tasks on the same page. Writes
``OUT/NAME.json`` (every failed episode, with its seed, fields and the actions it took, for
``qweb record --seed``) and ``OUT/NAME.md`` (the actions of the first 20 failures, one line each).
"""

from __future__ import annotations

import argparse
import json
import re
import time
from collections import Counter
from pathlib import Path
from typing import Any

from browser_env import env_id
from trainers.evaluation.bench import machine
from trainers.evaluation.experiment import evaluate_greedy

TEST_SEED = 10_000_000  # the benchmarks' held-out test block (benchmarks/bookflight.py, metaqweb.py)
SHOWN = 20  # failed episodes whose steps the Markdown lists (the JSON keeps every one)
KINDS = ("every goal item held, never submitted", "ran out of steps, goal items missing", "ended early, goal not held")


def value_shape(value: str) -> str:
    """A coarse form of an instruction value: "code" (AUH), "label" (Abu Dhabi, ... (AUH)), "number" or "words"."""
    value = str(value).strip()
    if re.fullmatch(r"[A-Z0-9]{2,4}", value):
        return "code"
    if "(" in value:
        return "label"
    if re.fullmatch(r"[\d\s/.:,-]+", value):
        return "number"
    return "words"


def failure_kind(row: dict[str, Any]) -> str:
    """How a failed ``run_episodes`` row failed (one of ``KINDS``)."""
    if not row.get("step_limit", row.get("truncated")):  # rows made before step_limit say "truncated"
        return KINDS[2]
    return KINDS[0] if row["potential_max"] >= 1.0 - 1e-9 else KINDS[1]


def analyse(result: dict[str, Any]) -> dict[str, Any]:
    """Failures of an evaluation with per-episode rows, by kind."""
    failed = [dict(row, kind=failure_kind(row)) for row in result["per_episode"] if not row["success"]]
    counts = Counter(row["kind"] for row in failed)
    shapes: dict[str, list[int]] = {}
    for row in result["per_episode"]:
        key = ", ".join(f"{k}: {value_shape(v)}" for k, v in row["fields"].items())
        won = shapes.setdefault(key, [0, 0])
        won[0] += bool(row["success"])
        won[1] += 1
    return {
        "episodes": result["episodes"], "success_rate": result["success_rate"],
        "failures": len(failed), "by_kind": {k: counts.get(k, 0) for k in KINDS},
        "by_value_shape": {k: {"episodes": n, "successes": w} for k, (w, n) in sorted(shapes.items())},
        "failed": failed,
    }


def markdown(report: dict[str, Any]) -> str:
    """The report as a Markdown page."""
    a = report["analysis"]
    lines = [
        f"# Failures of {report['policy']} on {report['env']} ({report['machine']})", "",
        f"`{report['command']}`", "",
        f"Greedy success {100 * a['success_rate']:.1f}% on {a['episodes']} held-out episodes "
        f"(seeds {report['seed']}..{report['seed'] + a['episodes'] - 1}); {a['failures']} failed.", "",
        "| how it failed | episodes |", "|---|---|",
        *(f"| {k} | {n} |" for k, n in a["by_kind"].items()), "",
        "Success by the form of the instruction's values (code: AUH; label: a menu label with its code in "
        "brackets; words: a name such as a city):", "",
        "| values | episodes | success % |", "|---|---|---|",
        *(f"| {k} | {v['episodes']} | {100 * v['successes'] / v['episodes']:.1f} |"
          for k, v in a["by_value_shape"].items()), "",
        "| seed | fields | steps | most goal items held at once | how it failed |", "|---|---|---|---|---|",
        *(f"| {r['seed']} | {', '.join(f'{k}={v}' for k, v in r['fields'].items())} | {r['steps']} | "
          f"{100 * r['potential_max']:.0f}% | {r['kind']} |" for r in a["failed"]), "",
    ]
    traced = [r for r in a["failed"] if r.get("actions")][:SHOWN]
    if traced:
        first = f" (the first {SHOWN})" if len(a["failed"]) > SHOWN else ""
        lines += [f"What each failed episode did, step by step{first}:",
                  "", *(f"- {r['seed']}: " + "; ".join(r["actions"]) for r in traced), ""]
    lines += ["Replay one: `qweb record --task TASK --policy CKPT --seed SEED --episodes 1 --out DIR`.", ""]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", required=True, help="a checkpoint (checkpoint.pt or best.pt)")
    ap.add_argument("--task", required=True)
    ap.add_argument("--name", required=True, help="file name of the report in --out")
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=TEST_SEED)
    ap.add_argument("--inet", help="an INET checkpoint: evaluate on MetaQWeb's generated tasks instead")
    ap.add_argument("--avoid-loops", action="store_true")
    ap.add_argument("--out", default="results/failures")
    args = ap.parse_args()
    if not Path(args.policy).is_file():
        ap.error(f"--policy {args.policy}: no such file")
    kwargs: dict[str, Any] = {}
    target = env_id(args.task)
    if args.inet:
        from trainers.meta.trainer import meta_task

        target, kwargs = env_id(meta_task(args.task)), {"inet": args.inet}
    t0 = time.perf_counter()
    result = evaluate_greedy(target, args.policy, args.episodes, args.seed, avoid_loops=args.avoid_loops,
                             per_episode=True, trace=True, **kwargs)
    command = "python benchmarks/failures.py " + " ".join(
        f"--{k.replace('_', '-')} {v}" if v is not True else f"--{k.replace('_', '-')}"
        for k, v in vars(args).items() if v not in (None, False))
    report = {"policy": args.policy, "env": target, "seed": args.seed, "machine": machine(), "command": command,
              "seconds": round(time.perf_counter() - t0, 1), "analysis": analyse(result)}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{args.name}.json").write_text(json.dumps(report, indent=1) + "\n")
    (out / f"{args.name}.md").write_text(markdown(report))
    print(markdown(report))


if __name__ == "__main__":
    main()
