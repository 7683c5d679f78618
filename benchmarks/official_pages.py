"""How many elements each official page of the general sweep shows at reset, against the element cap (issue #20).

Usage: python benchmarks/official_page_sizes.py [TASK ...] [--episodes 20] [--cap 100] [--out results/official]

Each task is reset on ``--episodes`` validation-block seeds with ``element_cap`` raised past any
page, and the observed tree is counted (hidden elements are not observed, as in training). A page
over ``--cap`` loses its last elements in tree order, often the Submit button appended at the end.
Writes ``OUT/page_sizes.json`` and ``OUT/page_sizes.md``; it runs no policy and trains nothing.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from official_suite import sweep_tasks  # benchmarks/official_suite.py, beside this script

from browser_env import make_env
from trainers.evaluation.bench import machine
from trainers.run.seeding import validation_seed

LARGE = 10_000
"""The element cap while counting: past any official page."""


def page_sizes(task: str, episodes: int) -> list[int]:
    """Elements observed at reset of ``episodes`` validation seeds of ``miniwob:TASK``."""
    env = make_env(f"miniwob:{task}", element_cap=LARGE)
    try:
        return [len(env.reset(seed=validation_seed(i))[0]["elements"]) for i in range(episodes)]
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tasks", nargs="*", help="official task names (default: the general sweep's)")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--cap", type=int, default=100, help="the element cap to compare with (default: 100)")
    ap.add_argument("--out", default="results/official")
    args = ap.parse_args(argv)
    tasks = [t.removeprefix("miniwob:") for t in args.tasks] or sweep_tasks()
    rows = []
    for task in tasks:
        sizes = page_sizes(task, args.episodes)
        rows.append({"task": task, "min": min(sizes), "max": max(sizes), "mean": round(sum(sizes) / len(sizes), 1),
                     "over_cap": sum(s > args.cap for s in sizes), "sizes": sizes})
        print(f"{task}: {min(sizes)}-{max(sizes)} elements, {rows[-1]['over_cap']} of {len(sizes)} over {args.cap}",
              flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = {"machine": machine(), "command": " ".join(["python benchmarks/official_page_sizes.py", *sys.argv[1:]]),
              "episodes": args.episodes, "cap": args.cap, "rows": rows}
    (out / "page_sizes.json").write_text(json.dumps(result, indent=1) + "\n")
    over = [r for r in rows if r["over_cap"]]
    lines = [f"# Official pages over the element cap of {args.cap} ({machine()})", "",
             f"Made by `{result['command']}`: elements observed at reset of {args.episodes} validation seeds per "
             f"task, the cap raised past any page. {len(over)} of {len(rows)} tasks have pages over {args.cap}; "
             "such a page loses its last elements in tree order (the Submit button, often).", "",
             "| task | elements (min-max) | mean | episodes over the cap |", "|---|---|---:|---:|"]
    lines += [f"| {r['task']} | {r['min']}-{r['max']} | {r['mean']} | {r['over_cap']} of {args.episodes} |"
              for r in sorted(over, key=lambda r: -r["over_cap"])]
    (out / "page_sizes.md").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
