"""INET on book-flight-form (paper: 96% of instructions generated fully right), and optionally a short MetaQWeb run.

Usage: python benchmarks/inet_bookflight.py [--steps 3000] [--pool 300] [--episodes 500] [--meta-steps 0]
Trains INET (qweb train-inet), evaluates it on held-out goals (qweb eval-inet), compares an
untrained INET and a uniformly random (element, attribute) choice, and with --meta-steps N
meta-trains QWeb for N env steps on the RRND + INET tasks (qweb train --trainer meta).
Writes results/inet.json and results/inet.md.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from agent import Vocabulary
from agent.inet import INET, INETConfig
from trainers.evaluation.bench import machine
from trainers.meta.inet_trainer import INETTrainer, Instructor, evaluate_inet_checkpoint, evaluate_instructions
from trainers.meta.instruction_env import InstructionSample, collect_pool
from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig
from trainers.run.seeding import eval_seed

TASK = "book-flight-form"


def random_choice_rate(samples: list[InstructionSample], seed: int = 0) -> float:
    """Share of instructions fully right when every key picks a uniform non-empty (element, attribute)."""
    from agent.encoding import ATTRIBUTES

    rng = np.random.default_rng(seed)
    right = 0
    for s in samples:
        pairs = [(e, a) for e, el in enumerate(s.elements) for a, n in enumerate(ATTRIBUTES) if str(el.get(n, ""))]
        right += all(pairs[int(rng.integers(len(pairs)))] in s.right_pairs(k) for k, _ in s.fields)
    return right / max(1, len(samples))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--pool", type=int, default=300)
    ap.add_argument("--episodes", type=int, default=500, help="held-out goals for the final evaluation")
    ap.add_argument("--meta-steps", type=int, default=0, help="MetaQWeb env steps after INET (0: skip)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="results")
    ap.add_argument("--runs", default="runs/bench-inet")
    args = ap.parse_args()
    torch.set_num_threads(1)
    runs = Path(args.runs)
    t0 = time.perf_counter()
    trainer = INETTrainer(TASK, INETConfig(), DQNConfig(seed=args.seed, eval_interval=500, checkpoint_interval=1000),
                          total_steps=args.steps, out_dir=runs / "inet", pool=args.pool, eval_pool=100, progress=False)
    trainer.run()
    train_s = time.perf_counter() - t0
    ckpt = runs / "inet" / "checkpoint.pt"
    result = evaluate_inet_checkpoint(str(ckpt), TASK, args.episodes, seed=1000)  # past the training-time eval pool
    samples = collect_pool(TASK, [eval_seed(1000 + i) for i in range(min(args.episodes, 100))])
    untrained = evaluate_instructions(Instructor(INET(INETConfig()).eval(), Vocabulary(), INETConfig(), trainer.keys),
                                      samples)["fully_right_rate"]
    summary = {
        "machine": machine(), "task": TASK, "train_steps": args.steps, "pool": len(trainer.pool),
        "train_seconds": round(train_s, 1), "held_out": result, "untrained_inet": untrained,
        "random_choice": random_choice_rate(samples, args.seed), "paper": 0.96,
        "command": f"python benchmarks/inet_bookflight.py --steps {args.steps} --pool {args.pool} "
                   f"--episodes {args.episodes} --meta-steps {args.meta_steps}",
    }
    if args.meta_steps > 0:
        from agent import QWebConfig
        from trainers.meta.trainer import MetaTrainer

        t1 = time.perf_counter()
        meta = MetaTrainer(TASK, ckpt, QWebConfig(shallow=True),
                           DQNConfig(seed=args.seed, eval_interval=max(500, args.meta_steps // 4), eval_episodes=20,
                                     checkpoint_interval=1000), RewardConfig(augment=True), CurriculumConfig(),
                           total_steps=args.meta_steps, out_dir=runs / "meta", progress=False).run()
        summary["meta"] = {"steps": meta.global_step, "episodes": meta.episodes, "seconds": round(time.perf_counter() - t1, 1),
                           "original_env": meta.eval.get("success_rate"),
                           "inet_tasks": meta.eval.get("meta", {}).get("success_rate"), "eval_episodes": 20}
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    (out / "inet.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "inet.md").write_text(render(summary))
    print(render(summary))


def render(s: dict) -> str:
    h = s["held_out"]
    lines = [
        "# INET on book-flight-form (MetaQWeb instructor, paper section 5.1)", "",
        f"Reproduce: `{s['command']}` ({s['machine']}; {s['train_seconds']} s to collect and train).", "",
        f"INET trained {s['train_steps']} one-step instruction episodes on {s['pool']} goal DOMs (oracle episodes "
        "stopped before Search), evaluated greedily on held-out episodes' goals. An instruction is fully right "
        "when every key's value is (see trainers/instruction_env.value_correct: tokens equal to the instruction "
        "value or to the value the goal item requires, e.g. the airport's menu label).", "",
        "| policy | instructions | fully right | field accuracy |", "|---|---|---|---|",
        f"| INET (trained) | {h['instructions']} | {h['fully_right_rate']:.3f} | {h['field_accuracy']:.3f} |",
        f"| INET (untrained) | 100 | {s['untrained_inet']:.3f} | |",
        f"| uniform (element, attribute) | 100 | {s['random_choice']:.3f} | |",
        f"| paper (INET) | | {s['paper']:.2f} | |", "",
        "Errors of the trained INET by field and cause:", "",
        "| field | wrong element | wrong attribute |", "|---|---|---|",
    ]
    keys = ["from", "to", "date"]
    lines += [f"| {k} | {h['errors'].get(k, {}).get('wrong element', 0)} | {h['errors'].get(k, {}).get('wrong attribute', 0)} |"
              for k in keys]
    lines.append(f"\nKeys whose goal tree showed no right value anywhere: {h['unsolvable']}.")
    if "meta" in s:
        m = s["meta"]
        lines += ["", "## MetaQWeb (short run)", "",
                  f"QWeb+SE trained {m['steps']} env steps ({m['episodes']} episodes, {m['seconds']} s) on RRND + INET "
                  f"tasks with the dense goal potential, no oracle. Greedy success on {m['eval_episodes']} held-out "
                  f"seeds: INET tasks {m['inet_tasks']}, original environment {m['original_env']} (paper: 0.96 and 0.99 "
                  "after full training)."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
