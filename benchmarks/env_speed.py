"""Random-policy steps per second, resets included, for every bundled task.

Usage: python benchmarks/env_speed.py [--seconds 10]
Writes results/env_speed.json and results/env_speed.md.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import browser_env
from trainers.bench import bench_env, machine

# Measured here on 2026-12-14 with the official MiniWoB++ gymnasium env (Selenium):
# about 14 steps/s on click-test-2 and login-user (the reference figure).
OFFICIAL_STEPS_PER_SECOND = 14.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    rows = [bench_env(t, args.seconds) for t in browser_env.bundled_tasks()]
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    (out / "env_speed.json").write_text(json.dumps({"machine": machine(), "rows": rows}, indent=1) + "\n")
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
    (out / "env_speed.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
