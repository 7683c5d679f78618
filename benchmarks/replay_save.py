"""Saving the replay at each checkpoint: seconds of the code at a commit and of this tree, alternating.

Usage:
    python benchmarks/replay_save.py [--against COMMIT] [--preset click-button/se] [--steps 12000]
                                     [--checkpoints 12] [--out results]

A run writes its whole replay at every checkpoint (``dqn.checkpoint_interval``, 1000 env steps in
the presets at book-flight's pace), so a 12k-step run packs its growing replay 12 times. This
collects ``--steps`` env steps of the preset's task (oracle 60%, random 40%, encoded as the trainer
encodes them: ``update_cost.collect_replay``), then replays that run's checkpoints: the buffer grows
by ``steps / checkpoints`` transitions between saves, and at each save the old code's
``ReplayBuffer.state_dict`` (``trainers/dqn/replay.py`` of ``--against``, read with ``git show``) and
this tree's are timed in turn, the order alternating. Both buffers hold the same transitions; their
state dicts must be equal tensor for tensor (the file format is unchanged).

Writes results/replay_save.json and results/replay_save.md.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from update_cost import collect_replay  # noqa: E402

from trainers.evaluation.bench import machine  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def old_module(commit: str):  # noqa: ANN201 - a module
    """``trainers/dqn/replay.py`` of ``commit``, loaded as a module of its own."""
    source = subprocess.run(["git", "show", f"{commit}:trainers/dqn/replay.py"], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout
    spec = importlib.util.spec_from_loader(f"replay_{commit}", loader=None)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    exec(compile(source, f"{commit}:trainers/dqn/replay.py", "exec"), module.__dict__)  # noqa: S102 - our own file
    return module


def same_state(a: dict, b: dict) -> bool:
    """Whether two replay state dicts hold the same metadata and tensors."""
    ta, tb = a["tensors"], b["tensors"]
    return a["meta"] == b["meta"] and ta.keys() == tb.keys() and all(
        ta[k].dtype == tb[k].dtype and torch.equal(ta[k], tb[k]) for k in ta)


def main() -> None:
    """Time the saves; write the JSON and the table."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--against", default="HEAD")
    p.add_argument("--preset", default="click-button/se")
    p.add_argument("--steps", type=int, default=12000)
    p.add_argument("--checkpoints", type=int, default=12)
    p.add_argument("--out", default="results")
    args = p.parse_args()

    from trainers.dqn.replay import ReplayBuffer
    from trainers.run.spec import fresh_spec

    spec = fresh_spec(preset=args.preset)
    source = collect_replay(spec, args.steps)
    n = len(source)
    rows = [(source.obs[i], source.actions[i], float(source.rewards[i]), source.next_obs[i], bool(source.dones[i]))
            for i in range(n)]
    old = old_module(args.against).ReplayBuffer(source.capacity)
    new = ReplayBuffer(source.capacity)
    per = max(1, n // args.checkpoints)
    saves = []
    for k in range(args.checkpoints):
        for row in rows[k * per:(k + 1) * per]:
            old.add(*row)
            new.add(*row)
        seconds = {}
        order = ("old", "new") if k % 2 == 0 else ("new", "old")
        states = {}
        for which in order:
            buf = old if which == "old" else new
            t = time.perf_counter()
            states[which] = buf.state_dict(tag=k)
            seconds[which] = time.perf_counter() - t
        if not same_state(states["old"], states["new"]):
            raise SystemExit(f"replay_save: the state dicts differ at save {k + 1}")
        saves.append({"save": k + 1, "transitions": len(new), "old_s": round(seconds["old"], 3),
                      "new_s": round(seconds["new"], 3)})
        print(f"save {k + 1}: {len(new)} transitions, old {seconds['old']:.2f} s, new {seconds['new']:.2f} s", flush=True)
    total_old, total_new = sum(s["old_s"] for s in saves), sum(s["new_s"] for s in saves)
    result = {"against": args.against, "preset": args.preset, "task": spec.task, "steps": args.steps,
              "transitions": n, "machine": machine(), "saves": saves, "total_old_s": round(total_old, 2),
              "total_new_s": round(total_new, 2), "ratio": round(total_old / total_new, 2)}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "replay_save.json").write_text(json.dumps(result, indent=1) + "\n")
    lines = [f"# Packing the replay at each checkpoint: old and new ({result['machine']})", "",
             f"`python benchmarks/replay_save.py --against {args.against} --preset {args.preset} --steps {args.steps} "
             f"--checkpoints {args.checkpoints}`: {n} transitions of {spec.task} (oracle 60%, random 40%), saved "
             f"{args.checkpoints} times as the buffer grows, old and new in turn; the state dicts are equal at every save.",
             "", "| save | transitions | old s | new s |", "|---:|---:|---:|---:|"]
    lines += [f"| {s['save']} | {s['transitions']} | {s['old_s']:.3f} | {s['new_s']:.3f} |" for s in saves]
    lines += ["", f"**All {args.checkpoints} saves: old {total_old:.1f} s, new {total_new:.1f} s, "
              f"{result['ratio']:.2f}x (one run, alternating).**"]
    (out / "replay_save.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[-1:]))


if __name__ == "__main__":
    main()
