"""One results row from a preset: train every seed, choose on validation, read the test block once.

Usage: python benchmarks/run.py PRESET --seeds 0 1 2 [--episodes 100] [--runs runs/presets] [--out results/presets]
                                [--set dqn.batch_size=64 ...]

For each training seed S the preset trains ``RUNS/PRESET/seed-S`` (``qweb train --preset PRESET --seed S``,
resumed when the folder already holds a checkpoint, so an interrupted row continues). The policy
tested is ``best.pt``, the best periodic evaluation's, which was chosen on the validation block; the
test block (``trainers.run.seeding.test_seed``) is read once per seed, at the end, and nothing before
reads it (kept in ``RUN/test.json`` under the policy's digest, so rerunning a row does not read it
again). The row's JSON (``OUT/<preset>.json``) keeps every seed's figure and every test episode
(seed, success, steps, reward), so any rate can be recounted; ``OUT/README.md`` is rebuilt from all
the JSON files: mean and min-max over seeds, and the interquartile mean with a 95% bootstrap
interval (Agarwal et al. 2021) where 5 or more seeds exist. The README's results table is the
same table, rewritten between its markers.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from browser_env import env_id
from trainers.evaluation.bench import machine
from trainers.evaluation.experiment import evaluate_greedy, read_run
from trainers.presets import load_preset, preset_header
from trainers.run.integrity import file_sha256
from trainers.run.seeding import test_seed

IQM_MIN_SEEDS = 5


def train_seed_run(preset: str, seed: int, out: Path, sets: list[str], version: int) -> None:
    """``qweb train --preset PRESET --seed S --out OUT`` (``--resume`` when OUT holds a checkpoint).

    A run trained by another version of the preset file is refused, not resumed or reused.
    """
    from trainers.cli.main import main as qweb

    if (out / "checkpoint.pt").exists():
        from trainers.run.checkpoint import load_checkpoint

        ckpt = load_checkpoint(out / "checkpoint.pt")
        trained_by = (ckpt.extra.get("run") or {}).get("preset_version")
        if trained_by != version:
            raise SystemExit(f"run.py: {out} was trained by version {trained_by} of {preset}, which is now version "
                             f"{version}: move that folder away or give another --runs")
        if ckpt.finished:
            return  # this seed is trained already
        argv = ["train", "--out", str(out), "--resume", "--no-progress"]
    else:
        argv = ["train", "--preset", preset, "--seed", str(seed), "--out", str(out), "--no-progress"]
        for s in sets:
            argv += ["--set", s]
    if qweb(argv) != 0:
        raise SystemExit(f"run.py: qweb {' '.join(argv)} failed")


def read_test_once(run: Path, policy: Path, evaluate, episodes: int) -> dict:
    """The test block's result for this policy, evaluated the first time and kept in ``RUN/test.json``.

    The file names the policy by its SHA-256, so a rerun of the row reads the kept episodes instead of
    evaluating the test block again, and a retrained policy is evaluated afresh.
    """
    digest = file_sha256(policy)
    kept = run / "test.json"
    if kept.exists():
        row = json.loads(kept.read_text())
        if row.get("policy_sha256") == digest and row.get("episodes") == episodes:
            return row["result"]
    result = evaluate()
    kept.write_text(json.dumps({"policy": policy.name, "policy_sha256": digest, "episodes": episodes,
                                "test_seed_start": test_seed(0), "result": result}))
    return result


def iqm(values: list[float]) -> float:
    """Interquartile mean: the mean of the middle half (25% trimmed each side, fractional ends weighted)."""
    x = np.sort(np.asarray(values, dtype=float))
    n = len(x)
    lo, hi = 0.25 * n, 0.75 * n
    weights = np.clip(np.minimum(np.arange(1, n + 1), hi) - np.maximum(np.arange(n), lo), 0, 1)
    return float((weights * x).sum() / weights.sum())


def bootstrap_interval(values: list[float], reps: int = 2000, seed: int = 0) -> tuple[float, float]:
    """95% percentile bootstrap interval of the IQM over seeds."""
    rng = np.random.default_rng(seed)
    x = np.asarray(values, dtype=float)
    stats = [iqm(list(rng.choice(x, size=len(x), replace=True))) for _ in range(reps)]
    return float(np.percentile(stats, 2.5)), float(np.percentile(stats, 97.5))


def summarise(per_seed: list[dict]) -> dict:
    """Mean, min and max of test success over seeds; IQM and its interval from IQM_MIN_SEEDS seeds."""
    rates = [s["test_success"] for s in per_seed]
    out = {"seeds": len(rates), "mean": float(np.mean(rates)), "min": min(rates), "max": max(rates),
           "mean_train_seconds": float(np.mean([s["train_seconds"] for s in per_seed]))}
    if len(rates) >= IQM_MIN_SEEDS:
        out["iqm"] = iqm(rates)
        out["iqm_ci95"] = list(bootstrap_interval(rates))
    return out


def table_lines(rows: list[dict]) -> list[str]:
    """The results table (the README's is this, verbatim): one row per preset, ours beside the paper's.

    The IQM column appears once a row has the IQM_MIN_SEEDS seeds it needs.
    """
    with_iqm = any("iqm" in row["summary"] for row in rows)
    head = ["preset", "task", "ours: mean % (min-max)", "seeds", "paper %", *(["IQM % (95% CI)"] * with_iqm),
            "train s per seed", "per seed %"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        s = row["summary"]
        header = preset_header(row["preset"])
        now = header[0] if header and "version" in row else None
        older = f" (version {row['version']}; the file is now {now})" if now not in (None, row.get("version")) else ""
        cells = [f"`{row['preset']}`{older}", row["task"], f"{100 * s['mean']:.1f} ({100 * s['min']:.0f}-{100 * s['max']:.0f})",
                 str(s["seeds"]) if s["seeds"] >= 3 else f"{s['seeds']} seed{'s' if s['seeds'] > 1 else ''} so far",
                 row.get("paper") or (header[1] if header else "")]
        if with_iqm:
            cells.append(f"{100 * s['iqm']:.1f} ({100 * s['iqm_ci95'][0]:.1f}-{100 * s['iqm_ci95'][1]:.1f})"
                         if "iqm" in s else "")
        cells += [f"{s['mean_train_seconds']:.0f}", ", ".join(f"{100 * r['test_success']:.0f}" for r in row["per_seed"])]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def write_table(out: Path) -> None:
    """``OUT/README.md`` from every row's JSON."""
    rows = [json.loads(path.read_text()) for path in sorted(out.glob("*.json"))]
    lines = [f"# Preset results: test success over training seeds ({machine()})", "",
             "Each row: `python benchmarks/run.py PRESET --seeds ...`. Policy: each seed's best.pt (chosen on the "
             "validation block); test block read once, after training. Train seconds: wall-clock of training, "
             "on this machine, often beside other work.", "", *table_lines(rows)]
    (out / "README.md").write_text("\n".join(lines) + "\n")
    update_readme(README, table_lines(rows))


README = Path(__file__).resolve().parents[1] / "README.md"
BEGIN, END = "<!-- benchmarks/run.py table: begin -->", "<!-- benchmarks/run.py table: end -->"


def update_readme(path: Path, table: list[str], begin: str = BEGIN, end: str = END) -> None:
    """Put the table between the README's markers, so its figures are always this command's output."""
    if not path.exists() or begin not in (text := path.read_text()):
        return
    head, rest = text.split(begin, 1)
    tail = rest.split(end, 1)[1]
    path.write_text(head + begin + "\n" + "\n".join(table) + "\n" + end + tail)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--episodes", type=int, default=100, help="test episodes per seed (default: 100)")
    ap.add_argument("--runs", default="runs/presets")
    ap.add_argument("--out", default="results/presets")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="TABLE.KEY=VALUE")
    args = ap.parse_args(argv)
    preset = load_preset(args.preset, args.sets)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    per_seed = []
    for seed in args.seeds:
        run = Path(args.runs) / args.preset / f"seed-{seed}"
        train_seed_run(args.preset, seed, run, args.sets, preset.version)
        policy = run / "best.pt" if (run / "best.pt").exists() else run / "checkpoint.pt"
        ev = read_test_once(run, policy, lambda p=policy: evaluate_greedy(
            env_id(preset.task), p, args.episodes, test_seed(0), per_episode=True), args.episodes)
        log = read_run(run)
        per_seed.append({
            "seed": seed, "policy": policy.name, "test_success": ev["success_rate"], "test_mean_reward": ev["mean_reward"],
            "env_steps": log.summary.get("global_step"), "train_seconds": round(log.wall_seconds, 1),
            "test_episodes": [{k: r[k] for k in ("seed", "success", "steps", "reward")} for r in ev["per_episode"]],
        })
        print(f"{args.preset} seed {seed}: test success {ev['success_rate']:.3f} "
              f"({policy.name}, {log.wall_seconds:.0f} s)")
    row = {"preset": args.preset, "version": preset.version, "task": preset.task, "paper": preset.paper, "sets": args.sets,
           "test_seed_start": test_seed(0), "episodes": args.episodes, "machine": machine(),
           "summary": summarise(per_seed), "per_seed": per_seed}
    (out / (args.preset.replace("/", "__") + ".json")).write_text(json.dumps(row, indent=1))
    write_table(out)
    s = row["summary"]
    print(f"{args.preset}: mean {100 * s['mean']:.1f}% (min {100 * s['min']:.0f}, max {100 * s['max']:.0f}) "
          f"over {s['seeds']} seeds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
