"""What the official pages of the general sweep show at reset: their size against the element cap, and
whether the instruction's words are on the page in the case the instruction writes them (issue #20).

Usage: python benchmarks/official_pages.py [TASK ...] [--episodes 20] [--cap 100] [--out results/official]

Each task is reset on ``--episodes`` validation-block seeds with ``element_cap`` raised past any
page, and the observed tree is read (hidden elements are not observed, as in training):
- its size: a page over ``--cap`` loses its last elements in tree order, often the Submit button
  appended at the end;
- each word of the instruction's field values (``agent.vocab.tokenize`` keeping case) is on the
  page as written, on the page only in another case ("Share" against a button whose only word is
  its class ``share``), or not on the page at all. With ``model.keep_case``, the word matches of
  the shallow encoding and the value slots see only the first.

Writes ``OUT/pages.json`` and ``OUT/pages.md``; it runs no policy and trains nothing.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from official_suite import sweep_tasks  # benchmarks/official_suite.py, beside this script

from agent.vocab import tokenize
from browser_env import make_env
from browser_env.elements import ELEMENT_ATTRIBUTES
from trainers.evaluation.bench import machine
from trainers.run.seeding import validation_seed

LARGE = 10_000
"""The element cap while reading: past any official page."""


def read_task(task: str, episodes: int) -> dict:
    """Page sizes and the instruction's value words by where the page has them, over ``episodes`` resets."""
    env = make_env(f"miniwob:{task}", element_cap=LARGE)
    sizes, words = [], {"as written": 0, "other case only": 0, "absent": 0}
    try:
        for i in range(episodes):
            obs, _ = env.reset(seed=validation_seed(i))
            sizes.append(len(obs["elements"]))
            page = {w for e in obs["elements"] for a in ELEMENT_ATTRIBUTES for w in tokenize(str(e.get(a, "")), True)}
            folded = {w.lower() for w in page}
            for f in obs["fields"]:
                for w in tokenize(str(f["value"]), True):
                    where = "as written" if w in page else "other case only" if w.lower() in folded else "absent"
                    words[where] += 1
    finally:
        env.close()
    return {"task": task, "min": min(sizes), "max": max(sizes), "mean": round(sum(sizes) / len(sizes), 1),
            "sizes": sizes, "value_words": words}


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
        row = read_task(task, args.episodes)
        row["over_cap"] = sum(s > args.cap for s in row["sizes"])
        rows.append(row)
        print(f"{task}: {row['min']}-{row['max']} elements, {row['over_cap']} of {args.episodes} over {args.cap}; "
              f"value words {row['value_words']}", flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = {"machine": machine(), "command": " ".join(["python benchmarks/official_pages.py", *sys.argv[1:]]),
              "episodes": args.episodes, "cap": args.cap, "rows": rows}
    (out / "pages.json").write_text(json.dumps(result, indent=1) + "\n")
    over = [r for r in rows if r["over_cap"]]

    def other_case(r: dict) -> float:
        n = sum(r["value_words"].values())
        return r["value_words"]["other case only"] / n if n else 0.0

    cased = [r for r in rows if other_case(r) > 0]
    lines = [f"# What the official pages show at reset ({machine()})", "",
             f"Made by `{result['command']}`: the observed tree at reset of {args.episodes} validation seeds per "
             "task, the element cap raised past any page.", "",
             f"## Pages over the element cap of {args.cap}", "",
             f"{len(over)} of {len(rows)} tasks have pages over {args.cap}; such a page loses its last elements in "
             "tree order (the Submit button, often).", "",
             "| task | elements (min-max) | mean | episodes over the cap |", "|---|---|---:|---:|"]
    lines += [f"| {r['task']} | {r['min']}-{r['max']} | {r['mean']} | {r['over_cap']} of {args.episodes} |"
              for r in sorted(over, key=lambda r: -r["over_cap"])]
    lines += ["", "## Instruction words the page has only in another case", "",
              f"{len(cased)} of {len(rows)} tasks: words of the instruction's values that are on the page only in "
              "another case. With `model.keep_case` (the general preset) the shallow encoding's word matches and "
              "the value slots do not see them.", "",
              "| task | value words | as written | other case only | absent |", "|---|---:|---:|---:|---:|"]
    lines += [f"| {r['task']} | {sum(r['value_words'].values())} | {r['value_words']['as written']} | "
              f"{r['value_words']['other case only']} | {r['value_words']['absent']} |"
              for r in sorted(cased, key=lambda r: -other_case(r))]
    (out / "pages.md").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
