"""results/train_profile.md: the report of benchmarks/profile_train.py, and what its numbers decided.

Usage: ``python benchmarks/profile_train.py report [--baseline OTHER.json]`` (every other section
of profile_train.py rewrites the report too).
"""

from __future__ import annotations

import statistics
from pathlib import Path

from trainers.evaluation.bench import machine

TRADEOFF_EVAL_INTERVAL = 200
REACH = 0.95
"""The trade-off table's "reached" column: first training evaluation (20 held-out episodes) at or above this."""
TIMERS = ("env", "encode", "act", "update", "eval", "checkpoint")

COMMANDS = [
    "python benchmarks/profile_train.py profile",
    "python benchmarks/profile_train.py compare --against 0461f42",
    "python benchmarks/profile_train.py compare --against 0461f42 --run runs/profile/click-dialog-1500",
    "python benchmarks/profile_train.py encoder",
    "python benchmarks/profile_train.py tradeoff --task enter-text --steps 1000 --seeds 0",
    "python benchmarks/profile_train.py tradeoff --task click-dialog --steps 1500 --seeds 0",
    "python benchmarks/profile_train.py tradeoff --task enter-password --steps 4000 --seeds 0 1",
    "python benchmarks/profile_train.py tradeoff --task enter-password --steps 4000 --seeds 0 1 --grid 1x32 "
    "--extra=\"--embedding-dim 16 --hidden-dim 32\"",
    "python benchmarks/profile_train.py report --baseline results/train_profile_before.json",
]
"""The commands that made results/train_profile.*."""

# What the measurements below decided (kept with the numbers they rest on).
DECISION = """\
- **What dominated, and what changed.** Gradient updates: 72% of the book-flight-form run's wall-clock and
  56% of click-dialog's before, with the browser second (13% and 31%). `td_update` now costs 1.36x less CPU
  on book-flight-form's replay and 1.66x less on click-dialog's (timed side by side above), with the same
  maths: Adam's fused kernel (one pass per tensor; the 20000 x 32 embedding table made the single-tensor
  loop cost 6-8 ms a step, fused 0.7-1.4 ms), one embedding lookup per batch instead of four (one dense
  gradient of the table instead of four summed), a flat `index_select` in place of `gather` with
  expanded indices (the tree reversal of the backward LSTM and the sibling sums of the shallow
  features), and the next batch's weight-free inputs (token lists, reversal index, shallow features)
  computed once for the target and the online net (`QWeb.prepare`). Updates are still the largest
  share (64% and 48%): what is left is the three forward passes and the backward through two 56-step
  LSTMs, which the maths needs. `collate` (4 ms of the 38) was left alone here; a later change packed
  the batch's elements and halved it (results/update_cost.md).
- **Defaults kept: `train_freq` 1, `batch_size` 32, `embedding_dim` 32 / `hidden_dim` 64.** On
  enter-password (4000 steps, seeds 0 and 1) `--train-freq 2` ended at 100% on both seeds (`train_freq` 1:
  99 and 95) in 62-64% of the wall-clock and reached 95% sooner in wall-clock on both; `train_freq` 4 was
  cheaper still but ended lower on average (91, 98). Batch 64 costs 20-60% more per update and did no
  better than batch 32 at the same replay rate: by transitions sampled per env step (batch / train_freq),
  64 gave 45 and 44% (1x64 collapsed late on both seeds), 32 gave 97 (1x32) and 99 (2x64), 16 gave 100
  (2x32) and 96 (4x64), 8 gave 94 (4x32). On the two easy tasks every setting passed 95% at the first
  evaluation and ended at 97-100%. So `--train-freq 2` is the measured better choice on these small tasks
  and worth passing for long runs; the default stays 1 because the evidence is one task and two seeds, the
  unsolved tasks (book-flight-form, social-media-all) are where the sample budget rather than wall-clock
  binds, and every committed result (results/qweb_tasks.md, `qweb demo`) was produced with `train_freq` 1
  by commands that rely on the default. The smaller encoder (16 / 32) saves a third of an update's CPU
  but learned nothing useful on enter-password in 4000 steps (0 and 13%), so the default size stays; the
  larger one (64 / 128) costs 1.7x.
- **`--num-envs 2`** halves the act time per env step (one forward pass for both pages) but on this
  2-core machine, with updates taking two thirds of the time, the run was no faster (138 s against
  126 s for one page, within this shared machine's noise): batching pages pays off where the browser's
  share is large, i.e. with a lower update rate."""


def pct(x: float) -> str:
    return f"{100 * x:.0f}%"


def write_report(store: dict, baseline: dict | None, out: Path) -> None:
    """results/train_profile.md from the stored rows."""
    lines = [
        f"# Training profile: where the wall-clock goes, and what an update costs ({machine()})",
        "",
        "Made by (`results/train_profile_before.json` is the `profile` section run on a checkout of commit "
        "0461f42, before the td_update changes):",
        "",
        "```bash",
        *COMMANDS,
        "```",
        "",
        "Each profile row is `qweb train --task T --steps N --out runs/profile/ROW --seed 0 [flags]`; its split is "
        "the trainer's own timers (summary.json), \"other\" the rest of the run's wall-clock (trainer set-up, "
        "metrics, replay bookkeeping). The td_update columns re-time 100 updates on the run's replay buffer: "
        "wall-clock and the thread's CPU time (the cost itself: the machine is shared, and wall-clock also "
        "counts the time other processes hold the cores).",
        "",
        "## Where the wall-clock goes",
        "",
        "| task | flags | env steps | wall (s) | steps/s | browser (env) | encode | act | update | eval | checkpoint "
        "| other | updates | ms/update in run | td_update wall ms | td_update CPU ms |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in store.get("profile", []):
        s = r["share"]
        lines.append(
            f"| {r['task']} | {r['flags'] or '(plain QWeb)'} | {r['steps']} | {r['wall_seconds']} | {r['steps_per_second']} | "
            + " | ".join(pct(s[k]) for k in (*TIMERS, "other"))
            + f" | {r['updates']} | {r['ms_per_update_in_run']} | {r['micro']['wall_ms']} | {r['micro']['cpu_ms']} |")
    if baseline and baseline.get("profile"):
        before = {r["row"]: r for r in baseline["profile"]}
        lines += [
            "", "## One update before and after the td_update changes", "",
            f"Before: the same script on {baseline.get('commit', 'the previous commit')} "
            f"({baseline.get('machine', '')}), run just before the rows above. Separate runs see different loads "
            "on this shared machine; the side-by-side timing below is the fair comparison.", "",
            "| task | flags | ms/update in run, before | after | td_update CPU ms, before | after | CPU speed-up "
            "| update share, before | after | run wall (s), before | after |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in store.get("profile", []):
            b = before.get(r["row"])
            if b is None:
                continue
            lines.append(
                f"| {r['task']} | {r['flags'] or '(plain QWeb)'} | {b['ms_per_update_in_run']} | {r['ms_per_update_in_run']} | "
                f"{b['micro']['cpu_ms']} | {r['micro']['cpu_ms']} | {b['micro']['cpu_ms'] / r['micro']['cpu_ms']:.2f}x | "
                f"{pct(b['share']['update'])} | {pct(r['share']['update'])} | {b['wall_seconds']} | {r['wall_seconds']} |")
    if store.get("compare"):
        lines += ["", "## td_update before and after, timed side by side", "",
                  "`python benchmarks/profile_train.py compare --against COMMIT --run RUN`: two processes, one on the "
                  "commit's code and one on this tree's, each with its own fresh trainer (its own optimizer choice) "
                  "holding the run's replay and weights, take turns timing 10 updates (median over the rounds), so "
                  "both see the same load.", "",
                  "| replay of | before: code of | rounds | wall ms before | after | CPU ms before | after | CPU speed-up |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in store["compare"]:
            b, a = r["before"], r["after"]
            lines.append(f"| {Path(r['run']).name} | {r['against']} | {r['rounds']} | {b['wall_ms']} | {a['wall_ms']} | "
                         f"{b['cpu_ms']} | {a['cpu_ms']} | {b['cpu_ms'] / a['cpu_ms']:.2f}x |")
    first = next((r for r in store.get("profile", []) if r.get("breakdown")), None)
    if first:
        lines += ["", f"## Parts of one update ({first['task']} {first['flags']}, batch {first['batch_size']}, "
                  "CPU ms, median of 40)", "",
                  "| part | CPU ms |", "|---|---|"]
        lines += [f"| {k} | {v} |" for k, v in first["breakdown"].items()]
        lines.append(f"| total | {sum(first['breakdown'].values()):.2f} |")
    if store.get("encoder"):
        lines += ["", "## Encoder size: cost of one update", "",
                  f"Fresh networks on the replay of {store['encoder'][0]['replay_of']} (batch 32; the table has "
                  "`vocab_size` 20000 rows whatever the size).", "",
                  "| embedding_dim | hidden_dim | parameters | td_update wall ms | td_update CPU ms |", "|---|---|---|---|---|"]
        lines += [f"| {r['embedding_dim']} | {r['hidden_dim']} | {r['parameters']:,} | {r['wall_ms']} | {r['cpu_ms']} |"
                  for r in store["encoder"]]
    for task, steps in dict.fromkeys((r["task"], r["steps"]) for r in store.get("tradeoff", [])):
        rows = [r for r in store["tradeoff"] if (r["task"], r["steps"]) == (task, steps)]
        lines += ["", f"## Update rate and batch size on {task} ({steps} env steps)", "",
                  f"`qweb train --task {task} --steps {steps} --seed S --train-freq F --batch-size B "
                  f"--eval-interval {TRADEOFF_EVAL_INTERVAL}`, then greedy success of the final checkpoint on 100 "
                  f"held-out episodes (seeds 10000000..). \"Reached\": the first training evaluation (20 held-out "
                  f"episodes, every {TRADEOFF_EVAL_INTERVAL} steps) at {100 * REACH:.0f}% or more, as env step / "
                  "wall-clock seconds, per seed (- = never).", "",
                  "| train_freq | batch_size | other flags | updates | update (s) | train wall (s) | success % per seed "
                  "| mean success % | reached (step / s) per seed |",
                  "|---|---|---|---|---|---|---|---|---|"]
        configs = dict.fromkeys((r["config"], r.get("extra", "")) for r in rows)
        for config, extra in sorted(configs, key=lambda c: (c[1], *tuple(int(x) for x in c[0].split("x"))[::-1])):
            group = sorted((r for r in rows if (r["config"], r.get("extra", "")) == (config, extra)), key=lambda r: r["seed"])
            seeds = ", ".join(f"{100 * r['success']:.0f} (s{r['seed']})" for r in group)
            mean = 100 * statistics.mean(r["success"] for r in group)
            reached = ", ".join(f"{r['reach']['step']} / {r['reach']['wall_seconds']:.0f}" if r.get("reach") else "-"
                                for r in group)
            lines.append(f"| {group[0]['train_freq']} | {group[0]['batch_size']} | {extra} | {group[0]['updates']} | "
                         f"{statistics.mean(r['update_seconds'] for r in group):.1f} | "
                         f"{statistics.mean(r['wall_seconds'] for r in group):.1f} | {seeds} | {mean:.0f} | {reached} |")
    if DECISION:
        lines += ["", "## What the numbers decided", "", DECISION]
    (out / "train_profile.md").write_text("\n".join(lines) + "\n")
