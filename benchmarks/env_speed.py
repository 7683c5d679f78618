"""Random-policy steps per second, resets included, for every bundled task.

Usage: python benchmarks/env_speed.py [--seconds 10]
Writes results/env_speed.json and results/env_speed.md.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import browser_env
from trainers.evaluation.bench import bench_env, bench_vector, machine

# Measured here on 2026-12-14 with the official MiniWoB++ gymnasium env (Selenium):
# about 14 steps/s on click-test-2 and login-user (the reference figure).
OFFICIAL_STEPS_PER_SECOND = 14.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--out", default="results")
    ap.add_argument("--num-envs", type=int, default=4, help="pages per vector env in the second table")
    ap.add_argument("--vector-tasks", nargs="*", default=["click-test", "login-user", "enter-text", "click-dialog"])
    args = ap.parse_args()
    rows = [bench_env(t, args.seconds) for t in browser_env.bundled_tasks()]
    vrows = [bench_vector(t, args.seconds, args.num_envs) for t in args.vector_tasks]
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    (out / "env_speed.json").write_text(json.dumps({"machine": machine(), "rows": rows, "vector": vrows}, indent=1) + "\n")
    lines = [
        f"# Environment speed: random policy, resets included ({machine()})",
        "",
        f"Command: `python benchmarks/env_speed.py --seconds {args.seconds:g}`. "
        f"Ratio: against the ~{OFFICIAL_STEPS_PER_SECOND:g} steps/s of the official MiniWoB++ env (Selenium) here.",
        "",
        "| task | steps/s | episodes/s | x official |",
        "|---|---|---|---|",
    ]
    for r in rows:
        ratio = r["steps_per_second"] / OFFICIAL_STEPS_PER_SECOND
        lines.append(f"| {r['task']} | {r['steps_per_second']} | {r['episodes_per_second']} | {ratio:.0f}x |")
    single = {r["task"]: r["steps_per_second"] for r in rows}
    lines += [
        "",
        f"## {args.num_envs} pages in one browser (`WebVectorEnv`, one batched round trip per step)",
        "",
        f"`qweb bench --task T --seconds {args.seconds:g} --num-envs {args.num_envs}`; "
        "steps count actions taken (autoreset steps excluded).",
        "",
        "| task | steps/s | episodes/s | x one env | x official |",
        "|---|---|---|---|---|",
    ]
    for r in vrows:
        sps = r["steps_per_second"]
        lines.append(
            f"| {r['task']} | {sps} | {r['episodes_per_second']} | {sps / single[r['task']]:.1f}x | "
            f"{sps / OFFICIAL_STEPS_PER_SECOND:.0f}x |"
        )
    (out / "env_speed.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
