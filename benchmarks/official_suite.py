"""The official MiniWoB++ suite, learned and reported as the field reports it, one task at a time.

Usage: python benchmarks/official_suite.py [TASK ...] [--paper | --general] [--seeds 0 1 2] [--episodes 100]
                                           [--runs runs/official] [--out results/official]

Each task is trained and tested exactly as ``benchmarks/run.py`` does a preset (each training
seed's ``best.pt`` chosen on the validation block, the test block read once), then its row is
written to ``OUT/<task>.json`` and the table ``OUT/README.md`` is rebuilt from every row there, so
an interrupted sweep continues where it stopped (finished seeds are read, not retrained) and any
subset can be run at any time.

- ``--paper`` (the default without TASKs): the paper's thirteen with the paper's variants, each
  its own preset ``miniwob/<task>/qweb`` (``miniwob/click-pie/se``, ``miniwob/social-media-all/se-ar``).
- ``--general``: every TASK with the one general preset ``miniwob/general``, only ``run.task`` set,
  no per-task tuning. Without TASKs, the sweep: every registered official task but those
  ``official_sweep.json`` leaves out, each with its reason (drag, coordinates, pixels, text the
  instruction does not hold, keys no action sends).

Success is the share of test episodes whose raw reward is +1, never the official env's
time-decayed reward. The table sets each task beside the published figures of
``benchmarks/official_anchors.json`` (QWeb paper, WGE, CC-Net, human) and gives the mean over the
tasks that every column reports.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from run import README, read_test_once, summarise, train_seed_run, update_readme  # benchmarks/run.py, beside this script

from browser_env import env_id
from trainers.evaluation.bench import machine
from trainers.evaluation.experiment import evaluate_greedy, read_run
from trainers.presets import list_presets, load_preset
from trainers.run.seeding import test_seed

PAPER_TASKS = ("click-button", "click-collapsible", "click-dialog", "click-link", "click-tab", "enter-text-dynamic",
               "enter-password", "login-user", "navigate-tree", "enter-date", "choose-list", "click-pie",
               "social-media-all")
"""The thirteen official tasks of the paper's Figure 4."""
GENERAL = "miniwob/general"
ANCHORS = json.loads((Path(__file__).with_name("official_anchors.json")).read_text())["tasks"]
COLUMNS = (("qweb_paper_percent", "QWeb paper", 1.0), ("wge_percent", "WGE", 1.0), ("cc_net", "CC-Net", 100.0),
           ("human", "human", 100.0))
"""Published columns: (key in the anchors, heading, factor to percent)."""
SWEEP = json.loads((Path(__file__).with_name("official_sweep.json")).read_text())


def sweep_tasks() -> list[str]:
    """The general sweep: every registered official task that ``official_sweep.json`` does not leave out."""
    from browser_env.official import official_tasks

    registered = sorted(t.removeprefix("miniwob:") for t in official_tasks())
    unknown = sorted(set(SWEEP["excluded"]) - set(registered))
    if unknown:
        raise SystemExit(f"official_suite: official_sweep.json leaves out tasks the package does not have: {unknown}")
    return [t for t in registered if t not in SWEEP["excluded"]]


def paper_preset(task: str) -> str:
    """The paper's variant of ``task`` as a preset name."""
    names = [n for n in list_presets() if n.startswith(f"miniwob/{task}/")]
    if not names:
        raise SystemExit(f"official_suite: no preset miniwob/{task}/... (the paper's thirteen have one each)")
    return names[0]


def run_task(task: str, preset: str, sets: list[str], seeds: list[int], episodes: int, runs: Path) -> dict:
    """Train and test ``task`` for every seed; the row of its JSON."""
    loaded = load_preset(preset, sets)
    per_seed = []
    for seed in seeds:
        folder = runs / ("general" if preset == GENERAL else "paper") / task / f"seed-{seed}"
        train_seed_run(preset, seed, folder, sets, loaded.version)
        policy = folder / "best.pt" if (folder / "best.pt").exists() else folder / "checkpoint.pt"
        ev = read_test_once(folder, policy, lambda p=policy: evaluate_greedy(
            env_id(loaded.task), p, episodes, test_seed(0), per_episode=True), episodes)
        log = read_run(folder)
        per_seed.append({"seed": seed, "policy": policy.name, "test_success": ev["success_rate"],
                         "env_steps": log.summary.get("global_step"), "train_seconds": round(log.wall_seconds, 1),
                         "test_episodes": [{k: r[k] for k in ("seed", "success", "steps", "reward")}
                                           for r in ev["per_episode"]]})
        print(f"miniwob:{task} seed {seed}: test success {ev['success_rate']:.3f} ({log.wall_seconds:.0f} s)", flush=True)
    return {"task": task, "preset": preset, "version": loaded.version, "sets": sets, "episodes": episodes,
            "test_seed_start": test_seed(0), "machine": machine(), "summary": summarise(per_seed), "per_seed": per_seed}


def _published(task: str, key: str, factor: float) -> float | None:
    text = ANCHORS.get(task, {}).get(key, "").split(" ")[0].rstrip("?")
    try:
        return float(text) * factor
    except ValueError:
        return None


NOT_REPLAYABLE = "†"
"""The full table's mark of a task whose episode is not a function of its seed."""


def replayable(task: str) -> bool:
    """Whether ``miniwob:TASK``'s episode is a function of its seed (True where the miniwob package is absent)."""
    try:
        from browser_env.official import official_tasks

        spec = official_tasks().get(f"miniwob:{task}")
    except ImportError:
        return True
    return spec is None or spec.deterministic


def table(rows: list[dict]) -> list[str]:
    """Task | qweb | the published columns, the mean over the tasks every column reports, and a note on replay."""
    head = ["task", "qweb: mean % (min-max)", "seeds", "preset", *(c[1] + " %" for c in COLUMNS), "train s per seed"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    shared, with_cc = [], []
    for row in sorted(rows, key=lambda r: r["task"]):
        s = row["summary"]
        published = [_published(row["task"], key, f) for key, _, f in COLUMNS]
        if all(p is not None for p in published):
            shared.append([100 * s["mean"], *published])
        if published[2] is not None:  # CC-Net: the goal of the sweep (issue 20) is its mean on the same tasks
            with_cc.append((100 * s["mean"], published[2]))
        name = row["task"] + ("" if replayable(row["task"]) else f" {NOT_REPLAYABLE}")
        preset = (f"`{row['preset']}`" + (f" v{row['version']}" if row.get("version") else "")
                  + (f" `{' '.join(row['sets'])}`" if row["sets"] else ""))
        cells = [name, f"{100 * s['mean']:.1f} ({100 * s['min']:.0f}-{100 * s['max']:.0f})",
                 str(s["seeds"]) if s["seeds"] >= 3 else f"{s['seeds']} seed{'s' if s['seeds'] > 1 else ''} so far", preset,
                 *("" if p is None else f"{p:.0f}" for p in published), _train_seconds(row)]
        lines.append("| " + " | ".join(cells) + " |")
    if shared:
        means = [sum(col) / len(shared) for col in zip(*shared, strict=True)]
        lines.append(f"| mean over the {len(shared)} tasks every column reports | {means[0]:.1f} | | | "
                     + " | ".join(f"{m:.1f}" for m in means[1:]) + " | |")
    if with_cc:
        ours, cc = (sum(col) / len(with_cc) for col in zip(*with_cc, strict=True))
        lines.append(f"| mean over the {len(with_cc)} tasks CC-Net reports | {ours:.1f} | | | | | {cc:.1f} | | |")
    if not all(replayable(row["task"]) for row in rows):
        lines += ["", f"{NOT_REPLAYABLE} Declared nondeterministic (`browser_env/official.py` says why for each): its "
                  "100 test episodes are the same fixed seeds as every task's, but replaying a seed need not give the "
                  "same episode, so a rerun of the row can differ by more than training alone."]
    return lines


def _train_seconds(row: dict) -> str:
    """The mean wall-clock of training over the row's seeds (this machine, often beside other work)."""
    seconds = [r["train_seconds"] for r in row.get("per_seed", []) if r.get("train_seconds") is not None]
    return f"{sum(seconds) / len(seconds):.0f}" if seconds else ""


WHY = "why.json"
"""Beside a table's rows: ``{task: {"version": N, "why": "...", "reports": ["results/failures/X.md", ...]}}``, the
reason a row is below the QWeb paper or CC-Net, written from its sorted failure analysis (``benchmarks/failures.py``)."""
ROOT = Path(__file__).resolve().parents[1]


def _repository_of(out: Path) -> Path:
    """The repository a table folder ``REPO/results/official/TABLE`` is in (this script's, for any other folder).

    A table written by the script of another checkout (a worktree) links the analyses beside the table.
    """
    out = out.resolve()
    return out.parents[2] if out.parent.name == "official" and out.parents[1].name == "results" else ROOT


def below_published(rows: list[dict], why: dict, out: Path) -> list[str]:
    """Every row below the QWeb paper or CC-Net with its reason and analysis, or that it has none yet."""
    lines = []
    for row in sorted(rows, key=lambda r: r["task"]):
        mean = round(100 * row["summary"]["mean"], 1)
        under = [f"{head} {p:.0f}" for key, head, f in (COLUMNS[0], COLUMNS[2])
                 if (p := _published(row["task"], key, f)) is not None and mean < round(p, 1)]
        if not under:
            continue
        entry = why.get(row["task"])
        head = f"- **{row['task']}** {mean:.1f} ({', '.join(under)}): "
        if entry is None:
            lines.append(head + "no failure analysis yet.")
            continue
        links = ", ".join(f"[analysis]({os.path.relpath(_repository_of(out) / r, out.resolve())})" for r in entry["reports"])
        stale = ("" if entry.get("version") == row.get("version")
                 else f" (the analysis is of version {entry.get('version')}; the row is version {row.get('version')})")
        lines.append(head + entry["why"] + f" {links}{stale}")
    return ["", "Rows below the QWeb paper or CC-Net, and why (each from a sorted failure analysis, "
            "`benchmarks/failures.py`, of that row's preset version):", *lines] if lines else []


BEGIN, END = "<!-- official_suite.py table: begin -->", "<!-- official_suite.py table: end -->"


def short_table(rows: list[dict]) -> list[str]:
    """The README's short table: task, qweb, seeds, the QWeb paper and CC-Net."""
    lines = ["| official task | qweb: mean % (min-max) | seeds | QWeb paper % | CC-Net % |", "|---|---|---|---|---|"]
    for row in sorted(rows, key=lambda r: r["task"]):
        s = row["summary"]
        paper, cc = (_published(row["task"], key, f) for key, _, f in (COLUMNS[0], COLUMNS[2]))
        lines.append(f"| miniwob:{row['task']} | {100 * s['mean']:.1f} ({100 * s['min']:.0f}-{100 * s['max']:.0f}) | "
                     f"{s['seeds']} | {'' if paper is None else f'{paper:.0f}'} | {'' if cc is None else f'{cc:.0f}'} |")
    return lines


def without_row(rows: list[dict]) -> list[str]:
    """The sweep's tasks that have no row: those the general preset cannot take (with why), then those not yet run."""
    try:
        sweep = sweep_tasks()
    except ImportError:  # no miniwob package: the sweep is not known here
        return []
    have = {row["task"] for row in rows}
    beyond = SWEEP.get("beyond_general", {})
    lines = [f"- {task}: not run, it {beyond[task]}." for task in sweep if task in beyond and task not in have]
    todo = [task for task in sweep if task not in beyond and task not in have]
    if todo:
        lines.append(f"- not yet run ({len(todo)}): {', '.join(todo)}.")
    return ["", f"Sweep tasks without a row ({len(sweep) - len(have & set(sweep))} of {len(sweep)}):", *lines] if lines else []


def write_table(out: Path) -> None:
    """``OUT/README.md`` from every task's JSON; the paper rows' short table into the README too."""
    rows = [json.loads(p.read_text()) for p in sorted(out.glob("*.json")) if p.name != WHY]
    why = json.loads((out / WHY).read_text()) if (out / WHY).exists() else {}
    if out.name == "paper":
        update_readme(README, short_table(rows), BEGIN, END)
    (out / "README.md").write_text("\n".join([
        f"# The official MiniWoB++ pages: test success ({machine()})", "",
        "Each row: `python benchmarks/official_suite.py TASK` (a paper preset) or `--general` (the one general "
        "preset). Success: raw reward +1 on 100 test-block episodes per training seed, each seed's best.pt chosen "
        "on the validation block. Published figures: benchmarks/official_anchors.json (CC-Net and human are mean "
        "scores, here in percent). Train seconds: wall-clock of training on this machine, often beside other work.",
        "", *table(rows), *below_published(rows, why, out), *(without_row(rows) if out.name == "general" else [])]) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tasks", nargs="*", help="official task names (default with --paper: the paper's thirteen)")
    which = ap.add_mutually_exclusive_group()
    which.add_argument("--paper", action="store_true", help="each task with its paper preset (the default)")
    which.add_argument("--general", action="store_true", help=f"every task with the one general preset {GENERAL}")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--episodes", type=int, default=100, help="test episodes per seed (default: 100)")
    ap.add_argument("--runs", default="runs/official")
    ap.add_argument("--out", default="results/official")
    args = ap.parse_args(argv)
    tasks = [t.removeprefix("miniwob:") for t in args.tasks] or (sweep_tasks() if args.general else list(PAPER_TASKS))
    out = Path(args.out) / ("general" if args.general else "paper")
    out.mkdir(parents=True, exist_ok=True)
    for task in tasks:
        preset, sets = (GENERAL, [f'run.task="miniwob:{task}"']) if args.general else (paper_preset(task), [])
        row = run_task(task, preset, sets, args.seeds, args.episodes, Path(args.runs))
        (out / f"{task}.json").write_text(json.dumps(row, indent=1))
        write_table(out)  # after every task: an interrupted sweep keeps what it finished
    print((out / "README.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
