"""Collected env steps per second and learner updates per second: Ray with 1, 2 and 4 actors against `qweb train`.

Usage:
    python benchmarks/ray_scaling.py [--preset click-button/qweb] [--steps 600] [--rounds 2] [--out results]

Each configuration trains the preset for ``--steps`` env steps from scratch (no evaluations
until the end): the single-process trainer (``trainers.dqn.trainer.Trainer``, what `qweb train`
runs), then ``RayTrainer`` with 1, 2 and 4 actors of one page each; the order alternates from
round to round on the same machine. Both learners run in this process, so ``Learner.after_step``
(one call per env step) and ``Learner.update`` are timed here: the rates are taken over the
steps after ``learning_starts`` (browser launch, Ray start-up and the final evaluation are left
out). ``busy`` is the share of that window the learner spent in updates.

Writes results/ray_scaling.json and results/ray_scaling.md.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from tempfile import TemporaryDirectory

import ray

from trainers.distributed.config import RayConfig
from trainers.distributed.trainer import RayTrainer
from trainers.dqn.learner import Learner
from trainers.dqn.trainer import Trainer
from trainers.evaluation.bench import machine
from trainers.run.spec import fresh_spec

TICKS: list[tuple[float, int]] = []
UPDATES: list[tuple[float, float]] = []


def _instrument() -> None:
    after_step, update = Learner.after_step, Learner.update

    def timed_after_step(self, global_step, lr):
        TICKS.append((time.perf_counter(), global_step))
        return after_step(self, global_step, lr)

    def timed_update(self):
        t0 = time.perf_counter()
        out = update(self)
        UPDATES.append((t0, time.perf_counter() - t0))
        return out

    Learner.after_step, Learner.update = timed_after_step, timed_update


def measure(name: str, preset: str, steps: int, out: Path) -> dict:
    spec = fresh_spec(preset=preset, steps=steps, seed=0, sets=("dqn.eval_interval=0", "dqn.checkpoint_interval=0"))
    c = spec.configs
    kwargs = dict(total_steps=spec.steps, out_dir=out, progress=False, env_kwargs=spec.env_kwargs(),
                  run_info=spec.run_info())
    TICKS.clear()
    UPDATES.clear()
    if name == "qweb train":
        trainer = Trainer(spec.task, c["model"], c["dqn"], c["reward"], c["curriculum"], **kwargs)
    else:
        n = int(name.split()[1])
        trainer = RayTrainer(spec.task, c["model"], c["dqn"], c["reward"], c["curriculum"], **kwargs,
                             ray_config=RayConfig(num_actors=n, actor_cpus=0.5))
    trainer.run()
    start = next(i for i, (_, s) in enumerate(TICKS) if s > c["dqn"].learning_starts)
    t0, s0 = TICKS[start]
    t1, s1 = TICKS[-1]
    ups = [d for t, d in UPDATES if t0 <= t <= t1]
    return {"config": name, "env_steps_per_s": round((s1 - s0) / (t1 - t0), 2),
            "updates_per_s": round(len(ups) / (t1 - t0), 2), "busy": round(sum(ups) / (t1 - t0), 3),
            "ms_per_update": round(1000 * statistics.mean(ups), 2) if ups else None, "window_steps": s1 - s0}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="click-button/qweb")
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--out", default="results")
    ap.add_argument("--report-only", action="store_true", help="rewrite ray_scaling.md from ray_scaling.json")
    args = ap.parse_args()
    if args.report_only:
        write_report(json.loads((Path(args.out) / "ray_scaling.json").read_text()), Path(args.out))
        return 0
    _instrument()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    configs = ["qweb train", "ray 1", "ray 2", "ray 4"]
    rows: list[dict] = []
    with TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for name in (configs if r % 2 == 0 else configs[::-1]):
                row = measure(name, args.preset, args.steps, Path(tmp) / f"{r}-{name.replace(' ', '-')}")
                row["round"] = r
                rows.append(row)
                print(json.dumps(row), file=sys.stderr)
    ray.shutdown()
    summary = []
    base = statistics.mean(x["env_steps_per_s"] for x in rows if x["config"] == "qweb train")
    for name in configs:
        mine = [x for x in rows if x["config"] == name]
        steps = statistics.mean(x["env_steps_per_s"] for x in mine)
        summary.append({"config": name, "env_steps_per_s": round(steps, 2),
                        "updates_per_s": round(statistics.mean(x["updates_per_s"] for x in mine), 2),
                        "busy": round(statistics.mean(x["busy"] for x in mine), 3),
                        "ms_per_update": round(statistics.mean(x["ms_per_update"] for x in mine), 2),
                        "vs_single_process": round(steps / base, 2)})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = {"machine": machine(), "preset": args.preset, "steps": args.steps, "rounds": args.rounds,
              "summary": summary, "runs": rows}
    (out / "ray_scaling.json").write_text(json.dumps(result, indent=1))
    write_report(result, out)
    return 0


def write_report(result: dict, out: Path) -> None:
    """results/ray_scaling.md from the figures (``--report-only`` rewrites it from ray_scaling.json)."""
    summary, rows = result["summary"], result["runs"]
    by = {s["config"]: s for s in summary}
    lines = [f"# Ray scaling on {result['preset']}: env steps/s and learner updates/s (issue #22)", "",
             f"Machine: {result['machine']}. Made by `python benchmarks/ray_scaling.py --preset {result['preset']} "
             f"--steps {result['steps']} --rounds {result['rounds']}`: each configuration trains {result['steps']} "
             "env steps from scratch, rounds alternate the order; rates over the steps after `learning_starts`. Ray "
             "actors: one page each, `ray.init(num_cpus=2)`, 0.5 CPU reserved per actor so 4 fit. The learner keeps "
             "the preset's replay ratio (one update per env step), so updates/s follow env steps/s.", "",
             "| config | env steps / s | updates / s | learner busy | ms / update | vs qweb train | steps/s per actor |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for s in summary:
        n = 1 if s["config"] == "qweb train" else int(s["config"].split()[1])
        lines.append(f"| {s['config']} | {s['env_steps_per_s']} | {s['updates_per_s']} | {s['busy']:.0%} | "
                     f"{s['ms_per_update']} | {s['vs_single_process']}x | {s['env_steps_per_s'] / n:.1f} |")
    lines += ["", "Per run: " + "; ".join(f"{x['config']} (round {x['round']}): {x['env_steps_per_s']}"
                                          for x in rows) + " env steps/s (the machine is shared: rounds differ).", ""]
    slower = [s["config"] for s in summary if s["config"] != "qweb train" and s["vs_single_process"] < 1.0]
    if slower:
        lines.append("**Slower than one process here:** " + ", ".join(slower) + ".")
    gain = by.get("ray 4", {}).get("env_steps_per_s", 0) / max(by.get("ray 2", {}).get("env_steps_per_s", 1), 1e-9) - 1
    per_actor = {c: by[c]["env_steps_per_s"] / int(c.split()[1]) for c in by if c != "qweb train"}
    lines += ["**Where 2 cores make it slower:** per actor. One actor collects "
              f"{per_actor.get('ray 1', 0):.1f} steps/s, but each of 4 only {per_actor.get('ray 4', 0):.1f}: "
              "the learner, every actor's Python process and every actor's Chromium share the same two cores "
              "(and Ray's own processes take a share), and with 2 actors or more the learner is busy "
              f"{by.get('ray 2', {}).get('busy', 0):.0%} of the time or more, so 2 -> 4 actors adds "
              f"{gain:.0%}"
              " only. What Ray wins over one process on 2 cores comes from overlap: the actors step their browsers "
              "while the learner updates, where `qweb train` does one after the other (its learner is busy "
              f"{by.get('qweb train', {}).get('busy', 0):.0%} of its wall-clock). On a cluster the figures that carry "
              "are one actor's rate and the learner's ms per update; docs/distributed.md builds the throughput model "
              "from them."]
    (out / "ray_scaling.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
