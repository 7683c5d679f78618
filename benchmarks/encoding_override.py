"""Evaluate a trained checkpoint with some observation-encoding switches changed, beside the checkpoint as saved.

Usage: python benchmarks/encoding_override.py --policy runs/bookflight/se-ar/checkpoint.pt
    --task book-flight-form --set value_match_within=true [--episodes 200] [--name NAME]

A probe of a diagnosis, not a training result: the weights stay as trained, only what the
encoder tells them changes (a ``QWebConfig`` field that adds no weights, such as
``value_match_within``). Both policies run greedily, with and without ``--avoid-loops``, on
the same held-out seeds (10000000 on). Writes results/encoding_override_<name>.json and .md.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from trainers.evaluation.bench import machine

EVAL_SEED = 10_000_000


def parse_value(text: str) -> object:
    """``true``/``false``, an int, a float, or the text itself."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def main() -> None:
    """Evaluate the checkpoint as saved and with the overrides; write the comparison."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", required=True)
    ap.add_argument("--task", required=True)
    ap.add_argument("--set", action="append", required=True, metavar="FIELD=VALUE", help="QWebConfig field to change")
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--name", default=None, help="results file suffix (default: the first field)")
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    from browser_env import make_env
    from trainers.evaluation.policy import GreedyPolicy
    from trainers.evaluation.rollout import run_episodes
    from trainers.run.checkpoint import load_policy

    loaded = load_policy(args.policy)
    names = {f.name for f in dataclasses.fields(loaded.config)}
    changes = {}
    for item in args.set:
        key, _, value = item.partition("=")
        if key not in names:
            raise SystemExit(f"--set {item}: QWebConfig has no field {key!r}")
        changes[key] = parse_value(value)
    configs = {"as saved": loaded.config, "changed": dataclasses.replace(loaded.config, **changes)}
    rows = []
    env = make_env(args.task)
    try:
        for label, config in configs.items():
            for loops in (False, True):
                policy = GreedyPolicy(loaded.model, loaded.vocab, config, name=args.policy, task=loaded.task,
                                      greedy=loaded.greedy, avoid_noops=loaded.avoid_noops,
                                      avoid_loops=loaded.avoid_loops or loops)
                ev = run_episodes(env, policy, args.episodes, EVAL_SEED)
                rows.append({"encoding": label, "avoid_loops": loops, "success": ev["success_rate"],
                             "mean_steps": ev["mean_steps"]})
                print(json.dumps(rows[-1]), flush=True)
    finally:
        env.close()
    name = args.name or next(iter(changes))
    out = Path(args.out)
    record = {"machine": machine(), "policy": args.policy, "task": args.task, "episodes": args.episodes,
              "changes": changes, "rows": rows}
    (out / f"encoding_override_{name}.json").write_text(json.dumps(record, indent=1) + "\n")
    lines = [f"# {args.policy} on {args.task} with {changes} ({machine()})", "",
             f"Greedy success on {args.episodes} held-out seeds from {EVAL_SEED}; the weights are the same in every row.",
             "", "| encoding | --avoid-loops | success % | mean steps |", "|---|---|---|---|"]
    lines += [f"| {r['encoding']} | {'yes' if r['avoid_loops'] else 'no'} | {100 * r['success']:.1f} | "
              f"{r['mean_steps']:.2f} |" for r in rows]
    (out / f"encoding_override_{name}.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
