"""The form filler's zero-shot figures (issue 21): one checkpoint trained on form-mix, tested where it never trained.

Usage: python benchmarks/form_filler.py [--policy PATH | --preset form-mix/se-ar --seed 0] [--episodes 100]
                                        [--form-episodes 30] [--runs runs/presets] [--out results/form_filler]

Without ``--policy`` the preset's seed is trained first, as ``benchmarks/run.py`` trains it
(``RUNS/PRESET/seed-S``, resumed when there), and its ``best.pt``, chosen on form-mix's validation
block, is the policy. Then, once each, on seeds of the test block (``trainers.run.seeding``):

- **held-out variants**: ``form-mix``'s test block: the five trained families, with page layouts,
  wordings and values the training block never drew (values are split by block);
- **left-out family**: ``form-checkout``, a family the training mix never holds;
- **hand-written forms**: every page of ``examples/forms/`` with its spec, written apart from the
  generator, ``--form-episodes`` each.

Each figure is kept in ``OUT/<name>.json`` (every episode) under the policy's SHA-256, so a rerun
reads the kept episodes instead of the test block again; ``OUT/README.md`` is rebuilt from them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from run import train_seed_run  # benchmarks/run.py, beside this script

from browser_env import env_id
from trainers.evaluation.bench import machine
from trainers.evaluation.experiment import evaluate_greedy
from trainers.presets import load_preset
from trainers.run.integrity import file_sha256
from trainers.run.seeding import test_seed

ROOT = Path(__file__).resolve().parents[1]
FORMS = ROOT / "examples" / "forms"
GOALS = {"held-out variants": 0.90, "left-out family": 0.80, "hand-written forms": 0.90}
"""Issue 21's bars for the shipped form filler."""


def evaluate_form(page: Path, spec: Path, policy: Path, episodes: int) -> dict:
    """Greedy episodes of ``policy`` on a hand-written form from the test block's first seed."""
    from browser_env.env import WebEnv
    from browser_env.forms import form_task
    from trainers.evaluation.policy import make_checkpoint_policy
    from trainers.evaluation.rollout import run_episodes

    greedy = make_checkpoint_policy(policy)
    env = WebEnv(form_task(page, spec), **greedy.page_kwargs())  # as its training observed pages (cap, label names)
    try:
        return run_episodes(env, greedy, episodes, test_seed(0))
    finally:
        env.close()


def kept(out: Path, name: str, policy: Path, episodes: int, evaluate) -> dict:
    """``evaluate()`` the first time for this policy and count, else the result kept in ``OUT/<name>.json``."""
    path = out / f"{name}.json"
    digest = file_sha256(policy)
    if path.exists():
        row = json.loads(path.read_text())
        if row.get("policy_sha256") == digest and row.get("episodes") == episodes:
            return row
    result = evaluate()
    row = {"name": name, "policy": str(policy), "policy_sha256": digest, "test_seed_start": test_seed(0),
           "machine": machine(), **result}
    path.write_text(json.dumps(row, indent=1) + "\n")
    return row


def write_readme(out: Path, policy: Path, rows: dict[str, list[dict]], command: str) -> None:
    """The table of the three figures (and each hand-written form's own line)."""
    lines = ["# The form filler, zero-shot (issue 21)", "",
             f"Policy: `{policy}`. Made by `{command}` ({machine()}). Success: the spec's goal holds "
             "at the submit click; episodes from the test block's first seed, read once per policy.", "",
             "| where | pages | episodes | success | goal |", "|---|---|---:|---:|---:|"]
    for group, results in rows.items():
        n = sum(r["episodes"] for r in results)
        won = sum(round(r["success_rate"] * r["episodes"]) for r in results)
        names = ", ".join(f"`{r['name']}`" for r in results)
        lines.append(f"| **{group}** | {names} | {n} | **{100 * won / n:.1f}%** | {100 * GOALS[group]:.0f}% |")
    lines += ["", "Each hand-written form:", "", "| form | episodes | success |", "|---|---:|---:|"]
    for r in rows["hand-written forms"]:
        lines.append(f"| `{r['name']}` | {r['episodes']} | {100 * r['success_rate']:.0f}% |")
    (out / "README.md").write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", help="a checkpoint to test (default: train --preset's --seed and take its best.pt)")
    ap.add_argument("--preset", default="form-mix/se-ar")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=100, help="test episodes of each generated task (default: 100)")
    ap.add_argument("--form-episodes", type=int, default=30, help="test episodes of each hand-written form (default: 30)")
    ap.add_argument("--runs", default="runs/presets")
    ap.add_argument("--out", default="results/form_filler")
    args = ap.parse_args(argv)
    if args.policy:
        policy = Path(args.policy)
    else:
        run = Path(args.runs) / args.preset / f"seed-{args.seed}"
        train_seed_run(args.preset, args.seed, run, [], load_preset(args.preset).version)
        policy = run / "best.pt"
    out = Path(args.out) / "zero_shot"
    out.mkdir(parents=True, exist_ok=True)

    def on_task(task: str):
        return lambda: evaluate_greedy(env_id(task), policy, args.episodes, test_seed(0), per_episode=True)

    rows = {"held-out variants": [kept(out, "form-mix", policy, args.episodes, on_task("form-mix"))],
            "left-out family": [kept(out, "form-checkout", policy, args.episodes, on_task("form-checkout"))],
            "hand-written forms": [kept(out, page.stem, policy, args.form_episodes,
                                        lambda page=page: evaluate_form(page, page.with_suffix(".json"), policy,
                                                                        args.form_episodes))
                                   for page in sorted(FORMS.glob("*.html")) if page.with_suffix(".json").exists()]}
    write_readme(out, policy, rows, "python benchmarks/form_filler.py " + " ".join(argv or sys.argv[1:]))
    for group, results in rows.items():
        n = sum(r["episodes"] for r in results)
        print(f"{group}: {100 * sum(r['success_rate'] * r['episodes'] for r in results) / n:.1f}% on {n} episodes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
