"""The quick start's main job, timed: ``qweb demo`` from a fresh folder, and what it reports.

Usage: python benchmarks/demo.py [--runs runs/demo-bench] [--out results]

Writes ``OUT/demo.json`` and ``OUT/demo.md``: the wall-clock of the whole command (training,
evaluation on the test block, recording), the training's own wall-clock, and the success rate on
the 100 test episodes, with the machine. The README's quick-start figures come from here.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

from trainers.evaluation.bench import machine
from trainers.evaluation.experiment import read_run


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default="runs/demo-bench")
    ap.add_argument("--out", default="results")
    args = ap.parse_args(argv)
    from trainers.cli.main import main as qweb

    runs = Path(args.runs)
    if runs.exists():
        shutil.rmtree(runs)  # a fresh demo, as on a new machine
    t0 = time.perf_counter()
    if qweb(["demo", "--out", str(runs)]) != 0:
        raise SystemExit("demo.py: qweb demo failed")
    wall = time.perf_counter() - t0
    ev = json.loads((runs / "eval.json").read_text())
    row = {"command": "qweb demo", "wall_seconds": round(wall, 1),
           "train_seconds": round(read_run(runs / "train").wall_seconds, 1),
           "episodes": ev["episodes"], "success_rate": ev["success_rate"],
           "first_seed": ev["per_episode"][0]["seed"], "machine": machine()}
    out = Path(args.out)
    (out / "demo.json").write_text(json.dumps(row, indent=1))
    (out / "demo.md").write_text(
        f"# qweb demo ({row['machine']})\n\n`python benchmarks/demo.py`: `qweb demo` from an empty folder.\n\n"
        f"| whole command (s) | training (s) | test episodes (from seed {row['first_seed']}) | greedy success |\n"
        f"|---|---|---|---|\n| {row['wall_seconds']} | {row['train_seconds']} | {row['episodes']} | "
        f"{100 * row['success_rate']:.0f}% |\n")
    print(json.dumps(row))
    return 0


if __name__ == "__main__":
    sys.exit(main())
