"""Every official MiniWoB++ task (the `miniwob` package) in the qweb environment.

Usage: python benchmarks/official_tasks.py [--steps 10] [--seed 11]
Writes results/official_tasks.json and results/official_tasks.md.

Per task, on one fresh environment: episode A (seed S, a seeded random policy, at most
--steps steps), episode B (seed S+1), then episode A again. A task *loads* when its
first reset works, *runs cleanly* when all three episodes end (terminated or truncated)
with a final reward of +1/-1, no exception and fields within ``max_fields``, and *replays*
when the two A episodes give the same observations and rewards step by step (the page
is not reloaded between them, so state leaking across episodes shows here).
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

import browser_env
from browser_env.official import official_tasks
from trainers.evaluation.bench import machine
from trainers.evaluation.rollout import RandomPolicy


class _Warnings(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


def _signature(obs: dict) -> tuple:
    return (obs["utterance"], tuple((f["key"], f["value"]) for f in obs["fields"]), tuple(
        (e["tag"], e["text"], e["value"], e["checked"], tuple(round(float(v)) for v in e["bbox"])) for e in obs["elements"]
    ))


def play(env, seed: int, steps: int) -> tuple[list, dict]:  # noqa: ANN001 - a gymnasium env
    """One random episode; returns its trajectory of signatures and a summary."""
    policy = RandomPolicy()
    policy.begin(seed)
    obs, info = env.reset(seed=seed)
    spec = env.unwrapped.task
    if len(obs["fields"]) > spec.max_fields:
        raise AssertionError(f"{len(obs['fields'])} fields > max_fields {spec.max_fields}")
    trace = [_signature(obs)]
    reward, terminated, truncated, n = 0.0, False, False, 0
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(policy.act(env, obs, info))
        n += 1
        trace.append((_signature(obs), reward, terminated, truncated))
    if reward not in (-1.0, 1.0):
        raise AssertionError(f"episode ended with reward {reward}")
    return trace, {"steps": n, "terminated": terminated, "success": bool(info["success"]), "utterance": obs["utterance"]}


def check_task(name: str, steps: int, seed: int) -> dict:
    """Load, run and replay one task; the row of the results table."""
    spec = official_tasks()[name]
    row = {"task": name, "declared_deterministic": spec.deterministic, "note": spec.note,
           "loads": False, "clean": False, "replays": None, "error": None}
    grab = _Warnings()
    logging.getLogger("browser_env").addHandler(grab)
    env = browser_env.make_env(name, max_steps=min(steps, spec.max_steps))
    t0 = time.perf_counter()
    try:
        env.reset(seed=seed)
        row["loads"] = True
        a1, row["episode"] = play(env, seed, steps)
        play(env, seed + 1, steps)
        a2, _ = play(env, seed, steps)
        row["clean"] = True
        row["replays"] = a1 == a2
    except Exception as exc:  # noqa: BLE001 - the table reports every failure
        row["error"] = f"{type(exc).__name__}: {str(exc).splitlines()[0][:300]}"
    finally:
        env.close()
        logging.getLogger("browser_env").removeHandler(grab)
    row["warnings"] = grab.messages[:3]
    row["seconds"] = round(time.perf_counter() - t0, 2)
    return row


def write_markdown(rows: list[dict], args: argparse.Namespace, path: Path, seconds: float) -> None:
    """The summary table and the list of problem tasks."""
    n = len(rows)
    loads = sum(r["loads"] for r in rows)
    clean = sum(r["clean"] for r in rows)
    declared = sum(r["declared_deterministic"] for r in rows)
    replays = sum(bool(r["replays"]) for r in rows)
    lines = [
        "# Official MiniWoB++ tasks in the qweb environment",
        "",
        f"Command: `python benchmarks/official_tasks.py --steps {args.steps} --seed {args.seed}` "
        f"(miniwob {_version()}, {seconds:.0f} s, {machine()}).",
        "Per task: random episodes on seeds S, S+1, S again, each at most "
        f"{args.steps} steps, on one environment (the page is not reloaded between episodes).",
        "",
        "| | tasks |",
        "|---|---|",
        f"| registered by the package | {n} |",
        f"| load (first reset works) | {loads} |",
        f"| run cleanly (3 episodes end with +1/-1, no error) | {clean} |",
        f"| declared deterministic (`TaskSpec.deterministic`) | {declared} |",
        f"| replayed seed S step for step in this run | {replays} |",
        "",
    ]
    bad = [r for r in rows if not r["clean"]]
    if bad:
        lines += ["## Failing tasks", "", "| task | error |", "|---|---|"]
        lines += [f"| {r['task']} | {r['error']} |" for r in bad]
        lines.append("")
    odd = [r for r in rows if r["clean"] and r["replays"] != r["declared_deterministic"]]
    if odd:
        lines += ["## Replay differs from the declared flag", "",
                  "A declared-nondeterministic task may replay in a short random episode; a declared-deterministic "
                  "one that does not replay is a bug to look at.", "", "| task | declared | replayed |", "|---|---|---|"]
        lines += [f"| {r['task']} | {r['declared_deterministic']} | {r['replays']} |" for r in odd]
        lines.append("")
    lines += ["## Tasks marked nondeterministic", "", "| task | reason |", "|---|---|"]
    lines += [f"| {r['task']} | {r['note']} |" for r in rows if not r["declared_deterministic"]]
    warned = [r for r in rows if r["warnings"]]
    if warned:
        lines += ["", "## Warnings", "", "| task | first warning |", "|---|---|"]
        lines += [f"| {r['task']} | {r['warnings'][0][:200]} |" for r in warned]
    path.write_text("\n".join(lines) + "\n")


def _version() -> str:
    import miniwob

    return miniwob.__version__


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=10, help="step cap per episode")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--tasks", nargs="*", help="only these (miniwob:<name>)")
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows = []
    keep = browser_env.make_env("click-test")  # holds the shared browser open between tasks
    keep.reset(seed=0)
    for name in args.tasks or official_tasks():
        rows.append(check_task(name, args.steps, args.seed))
        r = rows[-1]
        print(f"{r['task']:40} loads={r['loads']} clean={r['clean']} replays={r['replays']} {r['seconds']}s "
              f"{r['error'] or ''}", flush=True)
    keep.close()
    seconds = time.perf_counter() - t0
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    (out / "official_tasks.json").write_text(json.dumps({"machine": machine(), "rows": rows}, indent=1) + "\n")
    write_markdown(rows, args, out / "official_tasks.md", seconds)


if __name__ == "__main__":
    main()
