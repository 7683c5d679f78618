"""One TD update of book-flight-form/se-ar at batch 32, eager against ``torch.compile`` (a lever of issue #19).

Usage:
    python benchmarks/update_compile.py [--steps 400] [--rounds 10] [--mode default] [--out results]

Both sides are this tree's ``td_update`` on the same replay (``update_cost.collect_replay``), the
same starting weights and the same batches; "compiled" wraps the online and target networks'
``forward`` in ``torch.compile(dynamic=True)`` (a batch's element count changes every update).
The first 10 updates of each side are its warm-up, timed apart (compiling happens there); then
rounds of 10 updates alternate as in ``benchmarks/update_cost.py`` (CPU is ``time.process_time``,
torch on one thread).

Writes results/update_compile.json and results/update_compile.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import torch
from update_cost import PRESET, collect_replay, make_side, time_rounds  # benchmarks/update_cost.py, beside this script

from trainers.evaluation.bench import machine


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400, help="env steps collected into the replay")
    ap.add_argument("--rounds", type=int, default=10, help="alternating rounds of 10 updates (per side)")
    ap.add_argument("--mode", default="default", help="torch.compile mode (default, reduce-overhead, max-autotune)")
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    torch.set_num_threads(1)  # DQNConfig.torch_threads' default

    from agent import QWeb
    from trainers.dqn.learner import td_update
    from trainers.run.spec import fresh_spec

    spec = fresh_spec(preset=PRESET)
    model_config, dqn = spec.configs["model"], spec.configs["dqn"]
    rb = collect_replay(spec, args.steps)
    torch.manual_seed(0)
    weights = QWeb(model_config).state_dict()
    sides = {name: make_side(QWeb, weights, weights, model_config, dqn, rb) for name in ("eager", "compiled")}
    mode = None if args.mode == "default" else args.mode
    for net in ("model", "target"):
        sides["compiled"][net].forward = torch.compile(sides["compiled"][net].forward, dynamic=True, mode=mode)
    warmup = {}
    for name, s in sides.items():
        w0, c0 = time.perf_counter(), time.process_time()
        for _ in range(10):
            td_update(s["model"], s["target"], s["optimizer"], s["rb"], dqn)
        warmup[name] = {"cpu_s": round(time.process_time() - c0, 1), "wall_s": round(time.perf_counter() - w0, 1)}
    stats, diffs = time_rounds(sides, {name: td_update for name in sides}, dqn, args.rounds)
    result = {
        "machine": machine(), "torch": torch.__version__, "threads": torch.get_num_threads(),
        "command": " ".join(["python benchmarks/update_compile.py", *sys.argv[1:]]), "preset": PRESET,
        "batch_size": dqn.batch_size, "mode": args.mode, "warmup_10_updates": warmup,
        "eager": stats["eager"], "compiled": stats["compiled"],
        "ratio_eager_over_compiled": round(stats["eager"]["cpu_ms_mean"] / stats["compiled"]["cpu_ms_mean"], 2),
        "td_loss_max_abs_diff": max(diffs),
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "update_compile.json").write_text(json.dumps(result, indent=1) + "\n")
    e, c = result["eager"], result["compiled"]
    (out / "update_compile.md").write_text("\n".join([
        "# One TD update of book-flight-form/se-ar at batch 32: eager against torch.compile (issue #19)", "",
        f"Machine: {result['machine']}; torch {result['torch']}, {result['threads']} thread. Made by "
        f"`{result['command']}` (same tree, replay, weights and batches on both sides).", "",
        "| side | CPU ms / update (mean) | median round | fastest round | first 10 updates: CPU s | wall s |",
        "|---|---:|---:|---:|---:|---:|",
        *(f"| {name} | {s['cpu_ms_mean']} | {s['cpu_ms_median']} | {s['cpu_ms_min_round']} | "
          f"{warmup[name]['cpu_s']} | {warmup[name]['wall_s']} |" for name, s in (("eager", e), ("compiled", c))),
        "", f"**Eager / compiled CPU: {result['ratio_eager_over_compiled']}x** (above 1: compiling is faster). "
        f"The two td_loss series differ by at most {result['td_loss_max_abs_diff']:.2e}.", ""]))
    print(json.dumps({k: result[k] for k in ("ratio_eager_over_compiled", "td_loss_max_abs_diff", "warmup_10_updates")}))


if __name__ == "__main__":
    main()
