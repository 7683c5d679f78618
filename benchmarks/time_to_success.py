"""Time to success of a preset: env steps and wall-clock to the first validation evaluation at a threshold.

Usage: python benchmarks/time_to_success.py PRESET --seeds 0 1 2 [--threshold 0.99] [--episodes 100]
                                            [--against COMMIT | --compare-set TABLE.KEY=VALUE ...]
                                            [--against-preset NAME] [--against-limit SECONDS] [--set TABLE.KEY=VALUE ...]
                                            [--runs runs/tts] [--out results/time_to_success]

For each training seed the preset trains to its own steps (``qweb train --preset PRESET --seed S``,
continued when the folder already holds the run). Read from the run's ``metrics.jsonl``: the env
step and the wall-clock of the first periodic evaluation (the validation block) whose success is at
least the threshold, or "not reached". Then the run's ``best.pt`` (chosen on validation) is
evaluated once on the test block, by the same tree that trained it.

``--against COMMIT`` trains the same preset and seeds with that commit too (a ``git worktree``),
old and new alternating seed by seed on this machine, so a speed-up is a ratio of one run: the
ratio of the mean wall-clock to the threshold (and of the mean wall-clock of the whole run).
``--against-preset NAME`` trains that preset on the old side instead (a goal whose preset the old
commit did not have: ``click-button/se`` against the old ``click-button/qweb``).
``--against-limit SECONDS`` stops the old side's training after that much wall-clock (an old recipe
that needs hours): a seed stopped before the threshold reads "not reached within SECONDS", is not
tested, and the speed-up to the threshold is then a lower bound (SECONDS over the new mean).
``--compare-set`` does the same for a variant of the preset in this tree: the preset as it is, then
with those ``--set`` items, alternating. ``--set`` changes both sides (a shorter run, say).
Writes ``OUT/<preset>.json`` (every seed's figures) and ``OUT/<preset>.md``, and rebuilds ``OUT/README.md``:
one line per comparison in OUT, its ratio beside it.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from trainers.evaluation.bench import machine  # noqa: E402
from trainers.run.seeding import test_seed  # noqa: E402


def tree_for(commit: str | None, runs: Path) -> Path:
    """This checkout (None) or a worktree of ``commit`` under ``runs/trees``."""
    if commit is None:
        return ROOT
    sha = subprocess.run(["git", "rev-parse", "--short", commit], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout.strip()
    tree = (runs / "trees" / sha).resolve()
    if not tree.exists():
        tree.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(["git", "worktree", "add", "--detach", str(tree), sha], cwd=ROOT, check=True,
                       capture_output=True)
    return tree


def qweb(tree: Path, *args: str, limit: float | None = None) -> subprocess.CompletedProcess | None:
    """``qweb ARGS`` run by the code of ``tree`` (its own command-line module, whichever layout it has).

    None when ``limit`` seconds passed first: the command and its browsers were killed.
    """
    module = "trainers.cli.main" if (tree / "trainers" / "cli" / "main.py").exists() else "trainers.cli"
    env = {**os.environ, "PYTHONPATH": str(tree)}
    proc = subprocess.Popen([sys.executable, "-m", module, *args], cwd=tree, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=limit)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return None
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def first_reaching(metrics: Path, threshold: float) -> dict | None:
    """The first evaluation line at or above ``threshold``: its step and wall-clock."""
    for line in metrics.read_text().splitlines():
        row = json.loads(line)
        if row.get("eval/success_rate", -1.0) >= threshold:
            return {"step": row["global_step"], "seconds": row.get("time/wall_seconds")}
    return None


def stopped_seed(out: Path, seed: int, threshold: float, limit: float) -> dict:
    """A seed whose training ``limit`` stopped: what its metrics (every stage's) reached by then."""
    rows = [json.loads(x) for m in sorted(out.rglob("metrics.jsonl")) for x in m.read_text().splitlines()]
    evals = [r["eval/success_rate"] for r in rows if "eval/success_rate" in r]
    hits = [r for r in rows if r.get("eval/success_rate", -1.0) >= threshold]
    reached = {"step": hits[0]["global_step"], "seconds": hits[0].get("time/wall_seconds")} if hits else None
    return {"seed": seed, "reached": reached, "stopped_after_seconds": limit,
            "env_steps": max((r.get("global_step", 0) for r in rows), default=0),
            "best_validation": max(evals, default=None), "train_seconds": limit, "test_success": None,
            "test_episodes": []}


def run_seed(tree: Path, preset: str, seed: int, out: Path, threshold: float, episodes: int,
             sets: list[str] = (), limit: float | None = None) -> dict:
    """Train one seed with ``tree``'s code (continued when its folder holds the run), then test best.pt once.

    With ``limit``, training is stopped after that many seconds (not resumed when run again).
    """
    stopped = out / "stopped.json"
    if stopped.exists():
        return json.loads(stopped.read_text())
    if (out / "summary.json").exists():
        pass  # trained already: read it
    elif limit is not None:
        if out.exists():
            raise SystemExit(f"time_to_success: {out} holds an unfinished run; a limited run starts afresh")
        r = qweb(tree, "train", "--preset", preset, "--seed", str(seed), "--out", str(out), "--no-progress",
                 *(x for s in sets for x in ("--set", s)), limit=limit)
        if r is None:
            row = stopped_seed(out, seed, threshold, limit)
            stopped.write_text(json.dumps(row, indent=1))
            return row
        if r.returncode:
            raise SystemExit(f"time_to_success: training {out} failed:\n{r.stderr[-2000:]}")
    elif (out / "checkpoint.pt").exists():
        r = qweb(tree, "train", "--out", str(out), "--resume", "--no-progress")
        if r.returncode:
            raise SystemExit(f"time_to_success: resuming {out} failed:\n{r.stderr[-2000:]}")
    else:
        r = qweb(tree, "train", "--preset", preset, "--seed", str(seed), "--out", str(out), "--no-progress",
                 *(x for s in sets for x in ("--set", s)))
        if r.returncode:
            raise SystemExit(f"time_to_success: training {out} failed:\n{r.stderr[-2000:]}")
    summary = json.loads((out / "summary.json").read_text())
    kept = out / "test.json"
    if not kept.exists():
        policy = out / "best.pt" if (out / "best.pt").exists() else out / "checkpoint.pt"
        r = qweb(tree, "eval", "--task", summary["task"], "--policy", str(policy), "--episodes", str(episodes),
                 "--seed", str(test_seed(0)), "--json")
        if r.returncode:
            raise SystemExit(f"time_to_success: evaluating {policy} failed:\n{r.stderr[-2000:]}")
        kept.write_text(r.stdout)
    test = json.loads(kept.read_text())
    lines = [json.loads(x) for x in (out / "metrics.jsonl").read_text().splitlines()]
    return {"seed": seed, "reached": first_reaching(out / "metrics.jsonl", threshold),
            "env_steps": summary["global_step"], "train_seconds": max(x.get("time/wall_seconds", 0) for x in lines),
            "test_success": test["success_rate"], "test_episodes": [
                {k: r[k] for k in ("seed", "success", "steps")} for r in test.get("per_episode", [])]}


def mean(xs: list[float]) -> float | None:
    """The mean, or None of nothing."""
    return sum(xs) / len(xs) if xs else None


def ratio(old: float | None, new: float | None) -> float | None:
    """``old / new`` to 2 places (above 1: new is faster), or None when either is missing."""
    return round(old / new, 2) if old and new else None


def summarise(rows: list[dict]) -> dict:
    """Mean figures over seeds; the time to the threshold over the seeds that reached it.

    A seed stopped by the limit before the threshold counts its limit as a lower bound (``stopped``).
    """
    reached = [r["reached"] for r in rows if r["reached"]]
    tested = [r["test_success"] for r in rows if r["test_success"] is not None]
    stopped = [r for r in rows if r.get("stopped_after_seconds") and not r["reached"]]
    return {"seeds": len(rows), "reached": len(reached), "stopped": len(stopped),
            "mean_steps_to_threshold": mean([r["step"] for r in reached]),
            "mean_seconds_to_threshold": mean([r["seconds"] for r in reached]),
            "min_seconds_to_threshold": mean([*(r["seconds"] for r in reached),
                                             *(r["stopped_after_seconds"] for r in stopped)]) if stopped else None,
            "mean_train_seconds": mean([r["train_seconds"] for r in rows]),
            "mean_test_success": mean(tested), "min_test_success": min(tested, default=None),
            "max_test_success": max(tested, default=None)}


def table(result: dict) -> str:
    """The markdown of one run of this script."""
    lines = [f"# Time to {result['threshold']:.0%} on validation: {result['preset']} ({result['machine']})", "",
             f"Command: `{result['command']}`. Test: best.pt (chosen on validation), {result['episodes']} episodes of "
             "the test block, read once.", "",
             "| code | seed | steps to threshold | seconds to threshold | run seconds | test success |",
             "|---|---|---|---|---|---|"]
    for label, part in result["trees"].items():
        for r in part["per_seed"]:
            hit = r["reached"] or {}
            missed = (f"not reached within {r['stopped_after_seconds']:.0f} s (best validation "
                      f"{r['best_validation']}, {r['env_steps']} steps)" if r.get("stopped_after_seconds") else "not reached")
            test = "not tested" if r["test_success"] is None else f"{r['test_success']:.2f}"
            lines.append(f"| {label} | {r['seed']} | {hit.get('step', missed)} | {hit.get('seconds', '')} | "
                         f"{r['train_seconds']:.0f} | {test} |")
    lines.append("")
    for label, part in result["trees"].items():
        s = part["summary"]
        steps, secs = s["mean_steps_to_threshold"], s["mean_seconds_to_threshold"]
        test = ("no seed tested" if s["mean_test_success"] is None else f"test success mean {s['mean_test_success']:.3f} "
                f"(min {s['min_test_success']:.2f}, max {s['max_test_success']:.2f})")
        stopped = f" ({s['stopped']} stopped by the limit first)" if s.get("stopped") else ""
        lines.append(f"- {label}: reached on {s['reached']} of {s['seeds']} seeds{stopped}; mean to threshold "
                     f"{'-' if steps is None else f'{steps:.0f}'} steps, {'-' if secs is None else f'{secs:.1f}'} s; mean run "
                     f"{s['mean_train_seconds']:.0f} s; {test}")
    if "ratio" in result:
        ratio_ = result["ratio"]
        to = (f"at least {ratio_['to_threshold_at_least']}x to the threshold (a lower bound: the limit stopped the "
              "old side first)" if ratio_.get("to_threshold_at_least") else f"{ratio_['to_threshold']}x to the threshold")
        run = f"at least {ratio_['run']}x" if ratio_.get("to_threshold_at_least") else f"{ratio_['run']}x"
        lines.append(f"- speed-up of the second over {result['against']}, same run, alternating: "
                     f"{to}, {run} for the whole run")
    return "\n".join(lines) + "\n"


def index_line(name: str, result: dict) -> str | None:
    """One comparison's row of the index (None for a run without a second side)."""
    if "ratio" not in result:
        return None
    (old_label, old), (new_label, new) = result["trees"].items()
    r = result["ratio"]

    def side(label: str, part: dict) -> str:
        s, preset = part["summary"], part.get("preset", result["preset"])
        secs = s["mean_seconds_to_threshold"]
        at = (f"{secs:.0f} s" if secs is not None else
              f"not within {s['min_seconds_to_threshold']:.0f} s" if s.get("min_seconds_to_threshold") else "not reached")
        test = "" if s["mean_test_success"] is None else f", test {100 * s['mean_test_success']:.0f}%"
        return f"{label} `{preset}`: {at}{test}"

    to = (f"at least {r['to_threshold_at_least']}x" if r.get("to_threshold_at_least") else
          f"{r['to_threshold']}x" if r.get("to_threshold") else "-")
    return (f"| [{result['preset']}]({name}.md) | {result['threshold']:.0%} | {len(old['per_seed'])} | "
            f"{side(old_label, old)} | {side(new_label, new)} | {to} | {r['run']}x |")


def write_index(out: Path) -> None:
    """``OUT/README.md``: every comparison in ``out``, old and new side by side, with its ratio."""
    lines = ["# Time to success: old against new, each from one run", "",
             "Each row is one `python benchmarks/time_to_success.py ... --against COMMIT` (or `--compare-set`) run, its "
             "own markdown linked: old and new trained alternately, seed by seed, on this machine. Seconds: mean "
             "wall-clock to the first validation evaluation at the threshold; test: best.pt on 100 test-block episodes.",
             "", "| preset | threshold | seeds | old (or plain) | new (or variant) | speed-up to threshold | whole run |",
             "|---|---|---|---|---|---|---|"]
    for path in sorted(out.glob("*.json")):
        line = index_line(path.stem, json.loads(path.read_text()))
        if line:
            lines.append(line)
    (out / "README.md").write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--threshold", type=float, default=0.99, help="validation success that counts (default: 0.99)")
    ap.add_argument("--episodes", type=int, default=100, help="test episodes per seed (default: 100)")
    which = ap.add_mutually_exclusive_group()
    which.add_argument("--against", metavar="COMMIT", help="also train with COMMIT's code, alternating seed by seed")
    ap.add_argument("--against-preset", metavar="NAME", help="the preset the old side trains (default: the same)")
    ap.add_argument("--against-limit", type=float, metavar="SECONDS",
                    help="stop the old side's training after this much wall-clock (the ratio becomes a lower bound)")
    which.add_argument("--compare-set", action="append", default=[], metavar="TABLE.KEY=VALUE",
                       help="also train the preset with these keys changed, alternating seed by seed")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="TABLE.KEY=VALUE",
                    help="change a key on every side")
    ap.add_argument("--runs", default="runs/tts")
    ap.add_argument("--out", default="results/time_to_success")
    args = ap.parse_args(argv)
    if (args.against_limit is not None or args.against_preset) and not args.against:
        ap.error("--against-limit and --against-preset need --against")
    runs = Path(args.runs)
    # label: (code, preset, --set items, folder); the old (or plain) side first, then the new, each seed
    sides = {"this tree": (ROOT, args.preset, args.sets, "head")}
    if args.against:
        old = tree_for(args.against, runs)
        sides = {args.against: (old, args.against_preset or args.preset, args.sets, old.name), **sides}
    if args.compare_set:
        variant = "with " + " ".join(args.compare_set)
        sides = {**sides, variant: (ROOT, args.preset, [*args.sets, *args.compare_set],
                                    "head+" + "+".join(s.replace("=", "-") for s in args.compare_set))}
    per_tree: dict[str, list[dict]] = {label: [] for label in sides}
    for seed in args.seeds:
        for label, (tree, preset, sets, name) in sides.items():
            folder = runs / name / preset / f"seed-{seed}"
            limit = args.against_limit if label == args.against else None
            row = run_seed(tree, preset, seed, folder.resolve(), args.threshold, args.episodes, sets, limit)
            per_tree[label].append(row)
            print(f"{label} seed {seed}: threshold at {row['reached']}, test {row['test_success']}", flush=True)
    result = {"preset": args.preset, "threshold": args.threshold, "episodes": args.episodes, "machine": machine(),
              "command": "python benchmarks/time_to_success.py " + " ".join(argv if argv is not None else sys.argv[1:]),
              "trees": {k: {"summary": summarise(v), "per_seed": v, "preset": sides[k][1]} for k, v in per_tree.items()}}
    if args.against or args.compare_set:
        old_label, new_label = list(sides)
        old, new = (result["trees"][k]["summary"] for k in (old_label, new_label))
        result["against"] = old_label
        result["ratio"] = {"to_threshold": ratio(old["mean_seconds_to_threshold"], new["mean_seconds_to_threshold"]),
                           "run": ratio(old["mean_train_seconds"], new["mean_train_seconds"])}
        if old["stopped"]:
            result["ratio"]["to_threshold"] = None
            result["ratio"]["to_threshold_at_least"] = ratio(old["min_seconds_to_threshold"],
                                                             new["mean_seconds_to_threshold"])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = args.preset.replace("/", "__") + (f"__vs_{args.against}" if args.against else "") + (
        "__" + "_".join(s.split("=")[0] for s in args.compare_set) if args.compare_set else "")
    (out / f"{stem}.json").write_text(json.dumps(result, indent=1))
    (out / f"{stem}.md").write_text(table(result))
    write_index(out)
    print(table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
