"""Soak: many episodes on one environment; memory of Python and Chromium over time.

Usage: python benchmarks/soak.py [--episodes 10000] [--task login-user]
Writes results/soak.json, results/soak.md and results/soak.png. Every episode must
end with a +1/-1 reward; the browser's process count and page count must not grow.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import browser_env
from browser_env.session import browser_processes
from trainers.evaluation.bench import machine
from trainers.evaluation.rollout import RandomPolicy


def rss_kib(pid: int | str) -> int:
    """Resident set size of a process in KiB (0 if it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=10_000)
    ap.add_argument("--task", default="login-user")
    ap.add_argument("--every", type=int, default=250, help="sample memory every N episodes")
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    env = browser_env.make_env(args.task)
    policy = RandomPolicy()
    samples, bad_endings = [], 0
    start = time.perf_counter()
    try:
        for ep in range(args.episodes):
            policy.begin(ep)
            obs, info = env.reset(seed=ep)
            done, reward = False, 0.0
            while not done:
                obs, reward, terminated, truncated, info = env.step(policy.act(env, obs, info))
                done = terminated or truncated
            bad_endings += reward not in (1.0, -1.0)
            if ep % args.every == 0 or ep == args.episodes - 1:
                pids = browser_processes()
                samples.append({
                    "episode": ep, "seconds": round(time.perf_counter() - start, 1),
                    "python_mib": round(rss_kib("self") / 1024, 1),
                    "browser_mib": round(sum(rss_kib(p) for p in pids) / 1024, 1),
                    "browser_processes": len(pids), "pages": len(env.unwrapped._session.context.pages),
                })
                print(json.dumps(samples[-1]), flush=True)
    finally:
        env.close()
    warm = [s for s in samples if s["episode"] >= args.episodes // 10] or samples
    summary = {
        "machine": machine(), "task": args.task, "episodes": args.episodes, "bad_endings": bad_endings,
        "seconds": round(time.perf_counter() - start, 1),
        "python_growth_mib": round(warm[-1]["python_mib"] - warm[0]["python_mib"], 1),
        "browser_growth_mib": round(warm[-1]["browser_mib"] - warm[0]["browser_mib"], 1),
        "max_browser_processes": max(s["browser_processes"] for s in samples),
        "max_pages": max(s["pages"] for s in samples), "samples": samples,
    }
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    (out / "soak.json").write_text(json.dumps(summary, indent=1) + "\n")
    _plot(samples, out / "soak.png", args)
    (out / "soak.md").write_text(
        f"# Soak: {args.episodes} random-policy episodes of {args.task} on one environment ({machine()})\n\n"
        f"Command: `python benchmarks/soak.py --episodes {args.episodes} --task {args.task}`; {summary['seconds']} s.\n\n"
        f"- episodes not ending with +1/-1: {bad_endings}\n"
        f"- Python RSS growth after the first 10%: {summary['python_growth_mib']} MiB "
        f"({warm[0]['python_mib']} -> {warm[-1]['python_mib']} MiB)\n"
        f"- Chromium RSS growth after the first 10% (all its processes): {summary['browser_growth_mib']} MiB "
        f"({warm[0]['browser_mib']} -> {warm[-1]['browser_mib']} MiB)\n"
        f"- Chromium processes: at most {summary['max_browser_processes']}; pages open: at most {summary['max_pages']}\n\n"
        "![memory](soak.png)\n"
    )


def _plot(samples: list[dict], path: Path, args: argparse.Namespace) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.5))
    eps = [s["episode"] for s in samples]
    ax.plot(eps, [s["python_mib"] for s in samples], label="Python RSS (MiB)")
    ax.plot(eps, [s["browser_mib"] for s in samples], label="Chromium RSS, all processes (MiB)")
    ax.set_xlabel("episode")
    ax.set_ylabel("MiB")
    ax.set_ylim(bottom=0)
    ax.set_title(f"soak: {args.task}, {args.episodes} episodes")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    main()
