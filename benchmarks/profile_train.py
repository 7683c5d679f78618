"""Where a training run's wall-clock goes, what one gradient update costs, and the update-rate trade-off.

Usage:
    python benchmarks/profile_train.py profile [--rows TASK:STEPS[:FLAG,FLAG...] ...]
    python benchmarks/profile_train.py tradeoff [--task enter-text --steps 1000 --seeds 0 1 --grid 1x32 2x32 ...]
    python benchmarks/profile_train.py encoder        # td_update cost by encoder size, on the first profile run's replay
    python benchmarks/profile_train.py compare --against COMMIT [--run RUN]   # td_update of COMMIT and of this tree
    python benchmarks/profile_train.py report [--baseline OTHER.json]

The exact commands behind the committed results are ``profile_report.COMMANDS`` (also printed in the file).

Every section appends its rows to results/train_profile.json and rewrites results/train_profile.md.
A profile row is one run of

    qweb train --task T --steps N --out runs/profile/<row> --seed 0 --no-progress [flags]

whose time split is the trainer's own timers (``summary.json``: env, encode, act, update,
eval, checkpoint; "other" is the rest of the wall-clock), followed by a micro-benchmark of
``td_update`` on that run's replay buffer (the trainer resumed from its checkpoint): wall and
CPU (thread) time per update, the CPU time being what the update costs whatever else runs on
the machine. A trade-off row is ``qweb train`` with ``--train-freq F --batch-size B`` and the
checkpoint evaluated greedily on 100 held-out episodes (seeds 10000000..).

``--baseline`` puts the rows of the same script run on another commit beside these ones.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import torch
from profile_report import REACH, TIMERS, TRADEOFF_EVAL_INTERVAL, write_report

from browser_env import env_id
from trainers.cli.main import main as qweb
from trainers.evaluation.bench import machine
from trainers.evaluation.experiment import evaluate_greedy, read_run

EVAL_SEED = 10_000_000
PROFILE_ROWS = [
    "book-flight-form:1500:--shallow,--augment-reward",
    "click-dialog:1500",
    "book-flight-form:1500:--shallow,--augment-reward,--num-envs,2",
]
TRADEOFF_GRID = ["1x32", "2x32", "4x32", "1x64", "2x64", "4x64"]
"""train_freq x batch_size."""
ENCODER_SIZES = [(16, 32), (32, 64), (64, 128)]
"""(embedding_dim, hidden_dim); (32, 64) is QWebConfig's default."""

def row_name(task: str, steps: int, flags: list[str]) -> str:
    """A folder-safe name of a run."""
    return "-".join([task, str(steps), *(f.lstrip("-") for f in flags)])


def train(task: str, steps: int, flags: list[str], out: Path, seed: int = 0) -> float:
    """One fresh ``qweb train`` run in ``out``; returns its wall-clock seconds (browser start included)."""
    shutil.rmtree(out, ignore_errors=True)
    argv = ["train", "--task", task, "--steps", str(steps), "--out", str(out), "--seed", str(seed), "--no-progress",
            *flags]
    start = time.perf_counter()
    if qweb(argv) != 0:
        raise SystemExit(f"training failed: qweb {' '.join(argv)}")
    return time.perf_counter() - start


def bench_trainer(run: Path, into: Path, **model_changes: Any) -> Any:
    """A fresh ``Trainer`` of ``run``'s configs holding its replay buffer and weights (nothing is trained).

    The optimizer is the trainer's own fresh one (its implementation is the code's choice, not
    the checkpoint's). With ``model_changes`` the network is a fresh one of the changed config.
    Config fields this code does not know (a run written by newer code) are left out.
    """
    from agent import EncodedObs, QWebConfig
    from trainers.dqn.trainer import Trainer
    from trainers.run.checkpoint import load_checkpoint
    from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig

    ckpt = load_checkpoint(run / "checkpoint.pt")
    configs = []
    for cls, name in ((QWebConfig, "model"), (DQNConfig, "dqn"), (RewardConfig, "reward"), (CurriculumConfig, "curriculum")):
        known = {f.name for f in dataclasses.fields(cls)}
        values = {k: tuple(v) if isinstance(v, list) else v for k, v in ckpt.configs[name].items() if k in known}
        configs.append(cls(**values))
    configs[0] = dataclasses.replace(configs[0], **model_changes)
    trainer = Trainer(ckpt.task, *configs, total_steps=0, out_dir=into, progress=False)
    trainer.rb.load(run / "replay.pt", obs_cls=EncodedObs)
    if not model_changes:
        trainer.model.load_state_dict(ckpt.model)
        trainer.target.load_state_dict(ckpt.target)
    return trainer


def time_updates(trainer: Any, n: int) -> dict[str, float]:
    """Wall and CPU milliseconds per ``td_update`` (median of rounds of 10, after 5 warm-up updates)."""
    from trainers.dqn.learner import td_update

    def update() -> None:
        td_update(trainer.model, trainer.target, trainer.optimizer, trainer.rb, trainer.dqn)

    for _ in range(5):
        update()
    walls, cpus = [], []
    for _ in range(max(1, n // 10)):
        w0, c0 = time.perf_counter(), time.thread_time()
        for _ in range(10):
            update()
        walls.append((time.perf_counter() - w0) * 100)
        cpus.append((time.thread_time() - c0) * 100)
    return {"wall_ms": round(statistics.median(walls), 2), "cpu_ms": round(statistics.median(cpus), 2),
            "cpu_ms_min": round(min(cpus), 2)}


def update_breakdown(trainer: Any, n: int) -> dict[str, float] | None:
    """CPU ms per part of a td_update (its steps timed one by one; None on code without ``QWeb.prepare``)."""
    import torch.nn.functional as F

    from agent import best_composite_actions, collate, composite_q

    model, target, opt, rb, cfg = trainer.model, trainer.target, trainer.optimizer, trainer.rb, trainer.dqn
    if not hasattr(model, "prepare"):
        return None
    parts: dict[str, list[float]] = {}

    def lap(name: str, t0: float) -> float:
        now = time.thread_time()
        parts.setdefault(name, []).append((now - t0) * 1000)
        return now

    for _ in range(n + 5):
        t = time.thread_time()
        s = rb.sample(cfg.batch_size)
        batch, next_batch = collate(s.obs), collate(s.next_obs)
        t = lap("sample + collate (x2)", t)
        q_taken = composite_q(model(batch), s.actions)
        t = lap("online forward (with grad)", t)
        with torch.no_grad():
            inputs = target.prepare(next_batch)
            t = lap("prepare next batch", t)
            q_next = target(next_batch, inputs)
            t = lap("target forward", t)
            next_value = composite_q(q_next, best_composite_actions(model(next_batch, inputs)))
            t = lap("online forward (next, double-Q)", t)
            td_target = s.rewards + cfg.gamma ** cfg.n_steps * (1.0 - s.dones) * next_value
        loss = F.smooth_l1_loss(q_taken, td_target)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        t = lap("backward", t)
        torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.max_grad_norm)
        t = lap("clip grad norm", t)
        opt.step()
        lap("Adam step", t)
    return {k: round(statistics.median(v[5:]), 2) for k, v in parts.items()}


def run_profile(item: str, runs: Path) -> dict:
    """Train one profile row, then time its updates."""
    task, steps, *rest = item.split(":")
    flags = rest[0].split(",") if rest else []
    out = runs / row_name(task, int(steps), flags)
    wall = train(task, int(steps), flags, out)
    summary = json.loads((out / "summary.json").read_text())
    from trainers.run.checkpoint import load_checkpoint

    ckpt = load_checkpoint(out / "checkpoint.pt")
    updates = int(ckpt.counters.get("updates", 0))
    split = {k: float(summary["time"].get(k, 0.0)) for k in TIMERS}
    split["other"] = max(0.0, wall - sum(split.values()))
    with tempfile.TemporaryDirectory() as tmp:
        trainer = bench_trainer(out, Path(tmp) / "run")
        micro = time_updates(trainer, 100)
        breakdown = update_breakdown(trainer, 40)
        batch_size = trainer.dqn.batch_size
    return {
        "row": item, "task": task, "steps": int(steps), "flags": " ".join(flags), "run": str(out),
        "wall_seconds": round(wall, 1), "steps_per_second": round(int(steps) / wall, 1),
        "episodes": summary.get("episodes"), "updates": updates, "time": {k: round(v, 2) for k, v in split.items()},
        "share": {k: round(v / wall, 3) for k, v in split.items()},
        "ms_per_update_in_run": round(1000 * split["update"] / max(1, updates), 2),
        "ms_per_step": {k: round(1000 * split[k] / int(steps), 2) for k in ("env", "encode", "act")},
        "batch_size": batch_size, "micro": micro, "breakdown": breakdown, "eval_success": summary["eval"].get("success_rate"),
    }


def run_tradeoff(task: str, steps: int, config: str, seed: int, runs: Path, extra: list[str]) -> dict:
    """One train_freq x batch_size run (plus ``extra`` flags), evaluated on 100 held-out episodes."""
    freq, batch = (int(x) for x in config.split("x"))
    flags = ["--train-freq", str(freq), "--batch-size", str(batch), "--eval-interval", str(TRADEOFF_EVAL_INTERVAL), *extra]
    out = runs / "-".join(["tradeoff", task, str(steps), config, *(f.lstrip("-") for f in extra), f"s{seed}"])
    wall = train(task, steps, flags, out, seed)
    from trainers.run.checkpoint import load_checkpoint

    ev = evaluate_greedy(env_id(task), out / "checkpoint.pt", 100, EVAL_SEED)
    log = read_run(out)
    summary = log.summary
    updates = int(load_checkpoint(out / "checkpoint.pt").counters.get("updates", 0))
    reach = log.first_reaching(REACH)
    return {"task": task, "steps": steps, "config": config, "extra": " ".join(extra), "train_freq": freq,
            "batch_size": batch, "seed": seed,
            "success": ev["success_rate"], "wall_seconds": round(wall, 1),
            "update_seconds": round(summary["time"].get("update", 0.0), 1), "updates": updates,
            "ms_per_update_in_run": round(1000 * summary["time"].get("update", 0.0) / max(1, updates), 2), "reach": reach}


def run_encoder(store: dict) -> list[dict]:
    """td_update CPU ms for each encoder size, on the first profile row's replay (fresh networks)."""
    run = Path(store["profile"][0]["run"])
    rows = []
    for d, h in ENCODER_SIZES:
        with tempfile.TemporaryDirectory() as tmp:
            trainer = bench_trainer(run, Path(tmp) / "run", embedding_dim=d, hidden_dim=h)
            params = sum(p.numel() for p in trainer.model.parameters())
            rows.append({"embedding_dim": d, "hidden_dim": h, "parameters": params, "replay_of": str(run),
                         **time_updates(trainer, 60)})
    return rows


def serve_updates(run: Path) -> None:
    """``compare``'s timing process: each line N on stdin is answered by one JSON line timing N updates."""
    import sys

    from trainers.dqn.learner import td_update

    with tempfile.TemporaryDirectory() as tmp:
        trainer = bench_trainer(run, Path(tmp) / "run")
        args = (trainer.model, trainer.target, trainer.optimizer, trainer.rb, trainer.dqn)
        for _ in range(5):
            td_update(*args)
        print("ready", flush=True)
        for line in sys.stdin:
            n = int(line)
            w0, c0 = time.perf_counter(), time.thread_time()
            for _ in range(n):
                td_update(*args)
            print(json.dumps({"wall_ms": 1000 * (time.perf_counter() - w0) / n,
                              "cpu_ms": 1000 * (time.thread_time() - c0) / n}), flush=True)


def run_compare(against: str, run: Path, rounds: int) -> dict:
    """td_update of commit ``against`` and of this tree on the same replay, in alternating rounds of 10."""
    import os
    import subprocess
    import sys

    here = Path(__file__).resolve().parents[1]
    commit = subprocess.run(["git", "rev-parse", "--short", against], cwd=here, capture_output=True, text=True,
                            check=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "tree"
        tree.mkdir()
        archive = subprocess.run(["git", "archive", commit], cwd=here, capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
        workers = {}
        for name, root in (("before", tree), ("after", here)):
            env = {**os.environ, "PYTHONPATH": str(root)}
            workers[name] = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "worker", "--run",
                                              str(run.resolve())], cwd=root, env=env, stdin=subprocess.PIPE,
                                             stdout=subprocess.PIPE, text=True)
        times: dict[str, list[dict]] = {name: [] for name in workers}
        try:
            for proc in workers.values():
                while proc.stdout.readline().strip() != "ready":
                    if proc.poll() is not None:
                        raise SystemExit("a timing process failed")
            for _ in range(rounds):
                for name, proc in workers.items():
                    proc.stdin.write("10\n")
                    proc.stdin.flush()
                    times[name].append(json.loads(proc.stdout.readline()))
        finally:
            for proc in workers.values():
                proc.stdin.close()
                proc.wait()
    out = {"against": commit, "run": str(run), "rounds": rounds}
    for name, rows in times.items():
        out[name] = {k: round(statistics.median(r[k] for r in rows), 2) for k in ("wall_ms", "cpu_ms")}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("section", choices=["profile", "tradeoff", "encoder", "compare", "report", "worker"])
    ap.add_argument("--rows", nargs="*", default=PROFILE_ROWS, help="profile rows TASK:STEPS[:FLAG,FLAG...]")
    ap.add_argument("--task", default="enter-text", help="trade-off task")
    ap.add_argument("--steps", type=int, default=1000, help="trade-off env steps")
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 1], help="trade-off run seeds")
    ap.add_argument("--grid", nargs="*", default=TRADEOFF_GRID, help="trade-off configs FREQxBATCH")
    ap.add_argument("--extra", default="", help="trade-off: more qweb train flags, one string (e.g. an encoder size)")
    ap.add_argument("--against", default=None, help="compare: the commit whose td_update is timed beside this tree's")
    ap.add_argument("--run", default=None, help="compare: run folder whose replay is used (default: first profile row)")
    ap.add_argument("--rounds", type=int, default=12, help="compare: alternating rounds of 10 updates")
    ap.add_argument("--baseline", default=None, help="this script's JSON from another commit (before/after table)")
    ap.add_argument("--out", default="results")
    ap.add_argument("--json-name", default="train_profile.json")
    ap.add_argument("--runs", default="runs/profile")
    args = ap.parse_args()
    if args.section == "worker":
        serve_updates(Path(args.run))
        return
    out, runs = Path(args.out), Path(args.runs)
    out.mkdir(parents=True, exist_ok=True)
    store_path = out / args.json_name
    store = json.loads(store_path.read_text()) if store_path.exists() else {}
    store["machine"] = machine()
    if args.section == "profile":
        for item in args.rows:
            row = run_profile(item, runs)
            store["profile"] = [r for r in store.get("profile", []) if r["row"] != item] + [row]
            store_path.write_text(json.dumps(store, indent=1) + "\n")
            print(json.dumps(row), flush=True)
    elif args.section == "tradeoff":
        for config in args.grid:
            for seed in args.seeds:
                row = run_tradeoff(args.task, args.steps, config, seed, runs, args.extra.split())
                key = (row["task"], row["steps"], config, row["extra"], seed)
                store["tradeoff"] = [r for r in store.get("tradeoff", [])
                                     if (r["task"], r["steps"], r["config"], r.get("extra", ""), r["seed"]) != key] + [row]
                store_path.write_text(json.dumps(store, indent=1) + "\n")
                print(json.dumps(row), flush=True)
    elif args.section == "compare":
        run = Path(args.run) if args.run else Path(store["profile"][0]["run"])
        row = run_compare(args.against, run, args.rounds)
        store["compare"] = [r for r in store.get("compare", []) if r["run"] != row["run"]] + [row]
        store_path.write_text(json.dumps(store, indent=1) + "\n")
        print(json.dumps(row), flush=True)
    elif args.section == "encoder":
        store["encoder"] = run_encoder(store)
        store_path.write_text(json.dumps(store, indent=1) + "\n")
    baseline = json.loads(Path(args.baseline).read_text()) if args.baseline else None
    if args.section == "report" or args.json_name == "train_profile.json":
        write_report(store, baseline, out)


if __name__ == "__main__":
    main()
