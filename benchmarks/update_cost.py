"""One TD update of book-flight-form/se-ar at batch 32: CPU ms of the code at a commit and of this tree, alternating.

Usage:
    python benchmarks/update_cost.py [--against 5f2ff9c] [--steps 400] [--rounds 25] [--replay PATH] [--out results]

The replay is real book-flight-form: ``--steps`` env steps (``gymnasium.make("qweb/book-flight-form-v0")``
with the preset's element cap), each action the task's oracle with probability 0.6 and a uniformly
random one otherwise, so that half-filled forms, open menus and the open calendar all occur;
observations are encoded with the preset's model config and stored as the trainer stores them
(n-step transitions, ``NStepAccumulator``). ``--replay`` keeps it in a file for the next run.

"Old" is the code of commit ``--against`` itself: its ``agent/encoding.py``, ``agent/qweb.py``,
``agent/policy.py`` and ``trainers/dqn/learner.py`` read with ``git show`` and loaded as modules
(the old learner's ``collate``, ``composite_q``, ... bound to the old agent modules); "new" is
this tree's ``td_update``. Both start from the same weights, own an Adam and a copy of the same
replay with the same sampling seed, so they draw the same batches; their losses are compared
update by update. Timing: rounds of 10 updates, old and new taking turns (which goes first
alternates), after 10 warm-up updates each; CPU is ``time.process_time`` (torch on one thread, the
trainer's default). A per-part breakdown times each step of an update on its own (medians).

Writes results/update_cost.json and results/update_cost.md.
"""

from __future__ import annotations

import argparse
import copy
import json
import statistics
import subprocess
import sys
import time
import types
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from trainers.evaluation.bench import machine

PRESET = "book-flight-form/se-ar"
TARGET_MS = 10.0
"""Issue #19: one update at batch 32 costs at most this much CPU."""
ROOT = Path(__file__).resolve().parents[1]
OLD_FILES = {"encoding": "agent/encoding.py", "qweb": "agent/qweb.py", "policy": "agent/policy.py",
             "learner": "trainers/dqn/learner.py"}


def collect_replay(spec: Any, steps: int, seed: int = 0) -> Any:
    """A replay buffer of ``steps`` env steps of the preset's task (oracle 60%, random 40%)."""
    import gymnasium

    import browser_env  # noqa: F401 - registers the qweb/ ids
    from agent import Vocabulary, encode_observation
    from browser_env import env_id
    from trainers.dqn.learner import NStepAccumulator
    from trainers.dqn.replay import ReplayBuffer
    from trainers.evaluation.rollout import RandomPolicy

    model, dqn = spec.configs["model"], spec.configs["dqn"]
    vocab = Vocabulary(max_size=model.vocab_size, min_count=model.min_word_count)
    rb = ReplayBuffer(dqn.buffer_size, seed=dqn.seed)
    rng, policy = np.random.default_rng(seed), RandomPolicy()
    env = gymnasium.make(env_id(spec.task), **spec.env_kwargs())
    done_steps, episode = 0, 0
    try:
        while done_steps < steps:
            obs, info = env.reset(seed=seed + episode)
            policy.begin(seed + episode)
            episode += 1
            nstep = NStepAccumulator(dqn.n_steps, dqn.gamma)
            enc, done = encode_observation(obs, vocab, model), False
            while not done and done_steps < steps:
                action = env.unwrapped.oracle_action() if rng.random() < 0.6 else None
                action = action if action is not None else policy.act(env, obs, info)
                obs, reward, terminated, truncated, info = env.step(action)
                done_steps += 1
                nxt, done = encode_observation(obs, vocab, model), terminated or truncated
                row = torch.tensor([action["element"], action["kind"], action["field"]])
                for transition in nstep.add(enc, row, reward, nxt, terminated):
                    rb.add(*transition)
                enc = nxt
    finally:
        env.close()
    return rb


def load_old(commit: str) -> dict[str, types.ModuleType]:
    """The agent and learner modules of ``commit`` (``git show``), the learner bound to the old agent code."""
    mods: dict[str, types.ModuleType] = {}
    for name, path in OLD_FILES.items():
        source = subprocess.run(["git", "show", f"{commit}:{path}"], cwd=ROOT, capture_output=True, text=True,
                                check=True).stdout
        mod = types.ModuleType(f"old_{name}")
        mod.__file__ = f"{commit}:{path}"
        sys.modules[mod.__name__] = mod  # dataclasses look their module up
        exec(compile(source, mod.__file__, "exec"), mod.__dict__)  # noqa: S102 - the repo's own code at a commit
        mods[name] = mod
    learner = mods["learner"]
    learner.collate = mods["encoding"].collate
    for fn in ("composite_q", "best_composite_actions", "max_composite_q"):
        setattr(learner, fn, getattr(mods["policy"], fn))
    return mods


def make_side(qweb_cls: type, state: dict, target_state: dict, model_config: Any, dqn: Any, rb: Any) -> dict:
    """Networks with the given weights, a fused Adam as ``Learner`` builds it, and a copy of the replay."""
    model, target = qweb_cls(model_config), qweb_cls(model_config)
    model.load_state_dict(state)
    target.load_state_dict(target_state)
    target.requires_grad_(False)
    opt = torch.optim.Adam(model.parameters(), lr=dqn.learning_rate, fused=True)
    return {"model": model, "target": target, "optimizer": opt, "rb": copy.deepcopy(rb)}


def time_rounds(sides: dict[str, dict], updates: dict[str, Any], dqn: Any, rounds: int,
                per_round: int = 10) -> tuple[dict[str, dict], list[float]]:
    """CPU and wall ms per update of each side, in alternating rounds; and |td_loss old - new| of every update."""
    cpu: dict[str, list[float]] = {k: [] for k in sides}
    wall: dict[str, list[float]] = {k: [] for k in sides}
    losses: dict[str, list[float]] = {k: [] for k in sides}
    names = list(sides)
    for r in range(rounds):
        for name in names if r % 2 == 0 else names[::-1]:
            s, update = sides[name], updates[name]
            w0, c0 = time.perf_counter(), time.process_time()
            for _ in range(per_round):
                out = update(s["model"], s["target"], s["optimizer"], s["rb"], dqn)
                losses[name].append(out["losses/td_loss"])
            cpu[name].append((time.process_time() - c0) * 1000 / per_round)
            wall[name].append((time.perf_counter() - w0) * 1000 / per_round)
    stats = {name: {"cpu_ms_mean": round(statistics.fmean(cpu[name]), 2),
                    "cpu_ms_median": round(statistics.median(cpu[name]), 2),
                    "cpu_ms_min_round": round(min(cpu[name]), 2),
                    "wall_ms_mean": round(statistics.fmean(wall[name]), 2),
                    "updates": rounds * per_round, "cpu_ms_rounds": [round(x, 2) for x in cpu[name]]}
             for name in names}
    diffs = [abs(a - b) for a, b in zip(losses[names[0]], losses[names[1]], strict=True)]
    return stats, diffs


def breakdown_step(side: dict, mods: dict[str, Any], dqn: Any, parts: dict[str, list[float]]) -> None:
    """One update, its steps timed one by one (CPU ms appended to ``parts``); the steps of ``qweb_td_loss``."""
    model, target, opt, rb = side["model"], side["target"], side["optimizer"], side["rb"]
    collate, composite_q, best = mods["collate"], mods["composite_q"], mods["best_composite_actions"]

    def lap(name: str, t0: float) -> float:
        now = time.process_time()
        parts.setdefault(name, []).append((now - t0) * 1000)
        return now

    # The new QWeb computes the heads of the acted-on elements only where a TD loss reads no other.
    at = (lambda a: {"elements": a[:, 0]}) if mods["elements"] else (lambda a: {})  # noqa: E731
    t = time.process_time()
    s = rb.sample(dqn.batch_size)
    t = lap("sample", t)
    batch, next_batch = collate(s.obs), collate(s.next_obs)
    t = lap("collate (x2)", t)
    q_taken = composite_q(model(batch, **at(s.actions)), s.actions)
    t = lap("online forward (prepare included)", t)
    with torch.no_grad():
        inputs = target.prepare(next_batch)
        t = lap("prepare next batch", t)
        next_actions = best(model(next_batch, inputs))
        t = lap("online forward (next, double-Q)", t)
        next_value = composite_q(target(next_batch, inputs, **at(next_actions)), next_actions)
        t = lap("target forward", t)
        td_target = s.rewards + dqn.gamma ** dqn.n_steps * (1.0 - s.dones) * next_value.clamp(-dqn.value_clip,
                                                                                              dqn.value_clip)
    loss = F.smooth_l1_loss(q_taken, td_target)
    opt.zero_grad(set_to_none=True)
    loss.backward()
    t = lap("backward", t)
    torch.nn.utils.clip_grad_norm_(model.parameters(), dqn.max_grad_norm)
    t = lap("clip grad norm", t)
    opt.step()
    lap("Adam step", t)


def write_markdown(result: dict, out: Path) -> None:
    """results/update_cost.md from the result."""
    old, new = result["old"], result["new"]
    lines = [
        "# One TD update of book-flight-form/se-ar at batch 32: CPU ms, old and new (issue #19)",
        "",
        f"Machine: {result['machine']}; torch {result['torch']}, {result['threads']} thread. Made by:",
        "",
        "```bash",
        result["command"],
        "```",
        "",
        f"Replay: {result['replay']['transitions']} transitions of real book-flight-form pages "
        f"({result['replay']['env_steps']} env steps, oracle 60% / random 40%), "
        f"{result['replay']['mean_elements']} elements per page on average, at most {result['replay']['max_elements']}. "
        f"Old: commit `{result['against']}` (its agent and learner files loaded with `git show`); new: this tree.",
        "",
        "| code | CPU ms / update (mean) | median round | fastest round | wall ms / update | updates |",
        "|---|---:|---:|---:|---:|---:|",
        *(f"| {name} | {r['cpu_ms_mean']} | {r['cpu_ms_median']} | {r['cpu_ms_min_round']} | {r['wall_ms_mean']} | "
          f"{r['updates']} |" for name, r in (("old", old), ("new", new))),
        "",
        f"**Ratio (old / new CPU, one run, alternating rounds of 10): {result['ratio']}x.** Target: at most "
        f"{TARGET_MS:g} ms; {'met' if new['cpu_ms_mean'] <= TARGET_MS else 'not met'} on this machine.",
        "",
        f"Same batches, same starting weights: the two td_loss series differ by at most "
        f"{result['td_loss_max_abs_diff']:.2e} over {len(old['cpu_ms_rounds']) * 10} updates (float rounding; "
        "the maths itself is pinned by tests/trainers/test_update_equivalence.py).",
        "",
        "Per part (median CPU ms of each step of an update timed on its own, old and new alternating):",
        "",
        "| part | old | new |",
        "|---|---:|---:|",
        *(f"| {part} | {result['breakdown']['old'][part]} | {result['breakdown']['new'][part]} |"
          for part in result["breakdown"]["old"]),
        f"| sum | {round(sum(result['breakdown']['old'].values()), 2)} | "
        f"{round(sum(result['breakdown']['new'].values()), 2)} |",
        "",
        result["notes"],
        "",
    ]
    out.write_text("\n".join(lines))


NOTES = """\
What the new update does differently, with the same mathematics (tests/trainers/test_update_equivalence.py
compares loss, Q values and every gradient with a page-by-page reference of the paper's network):
- **Packed elements** (`agent/packing.py`). The network runs on the K real elements of a batch, not
  the B x N padded slots (about 2.4 times fewer rows here: a few 56-element calendar pages beside
  many 14-17-element forms); Q values are scattered back to the padded shape at the end.
- **Bucketed biLSTM.** Trees of similar length run together, time-major (an exact split of the
  sorted lengths minimising row-steps plus a per-call cost), instead of one block padded to the
  longest tree; bucket shapes are rounded to four values per octave so that oneDNN's cache of
  1024 primitives holds them all. PackedSequence was left out: on CPU it runs without oneDNN
  (slower forward, 3x slower backward).
- **One element per page where the loss reads one.** The online pass on the batch and the
  target pass on the next batch compute their heads for the acted-on (or double-Q chosen) element
  only, and each LSTM direction reads the tree only up to that element; the double-Q pass, which
  takes a max over every action, stays whole.
- **Sparse shallow features.** `collate` no longer builds the (B, N, F, 144) dense tensor, and the
  shallow element head, linear before its tanh, is summed from the ~1000 non-zero entries of a
  batch instead of a (K, 288) matrix (`ObsBatch.shallow` still gives the dense tensor on demand).
- **Cheaper collate and prepare.** One concatenation and one indexed write per field instead of a
  copy per observation; the weight-free index work in numpy (a fraction of torch's cost per call on
  arrays this small).

What is left is mostly the biLSTM (oneDNN): per update two passes with backward (about 3 ms per
direction, fixed per-step and per-call costs included) and four without; its cost is set by the
56-step calendar trees. Then the per-op overhead of three forward passes (each op some 10-30 us on
this shared 2-core machine), the backward of the rest, and the 20000 x 32 embedding table's dense
gradient, norm and Adam step (about 3 ms, the same in both)."""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", default="5f2ff9c", help="the commit whose update is 'old'")
    ap.add_argument("--steps", type=int, default=400, help="env steps collected into the replay")
    ap.add_argument("--rounds", type=int, default=25, help="alternating rounds of 10 updates (per side)")
    ap.add_argument("--breakdown", type=int, default=60, help="updates per side timed part by part")
    ap.add_argument("--replay", default=None, help="replay file: read if it exists, else collected and written")
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    torch.set_num_threads(1)  # DQNConfig.torch_threads' default

    from agent import EncodedObs, QWeb, best_composite_actions, collate, composite_q
    from trainers.dqn.learner import td_update
    from trainers.dqn.replay import ReplayBuffer
    from trainers.run.spec import fresh_spec

    spec = fresh_spec(preset=PRESET)
    model_config, dqn = spec.configs["model"], spec.configs["dqn"]
    replay_path = Path(args.replay) if args.replay else None
    if replay_path is not None and replay_path.exists():
        rb = ReplayBuffer(dqn.buffer_size, seed=dqn.seed)
        rb.load(replay_path, EncodedObs)
    else:
        rb = collect_replay(spec, args.steps)
        if replay_path is not None:
            rb.save(replay_path)
    pages = rb.obs[: len(rb)] + rb.next_obs[: len(rb)]
    old = load_old(args.against)

    torch.manual_seed(0)
    weights = QWeb(model_config).state_dict()  # online and target start equal, as in Learner
    sides = {"old": make_side(old["qweb"].QWeb, weights, weights, model_config, dqn, rb),
             "new": make_side(QWeb, weights, weights, model_config, dqn, rb)}
    updates = {"old": old["learner"].td_update, "new": td_update}
    for name, s in sides.items():  # warm-up (first calls create oneDNN primitives), same batches on both
        for _ in range(10):
            updates[name](s["model"], s["target"], s["optimizer"], s["rb"], dqn)
    stats, diffs = time_rounds(sides, updates, dqn, args.rounds)
    parts: dict[str, dict[str, list[float]]] = {"old": {}, "new": {}}
    mods = {"old": {"collate": old["encoding"].collate, "composite_q": old["policy"].composite_q,
                    "best_composite_actions": old["policy"].best_composite_actions, "elements": False},
            "new": {"collate": collate, "composite_q": composite_q, "best_composite_actions": best_composite_actions,
                    "elements": True}}
    for _ in range(args.breakdown):
        for name in sides:
            breakdown_step(sides[name], mods[name], dqn, parts[name])
    result = {
        "machine": machine(), "torch": torch.__version__, "threads": torch.get_num_threads(),
        "command": " ".join(["python benchmarks/update_cost.py", *sys.argv[1:]]),
        "preset": PRESET, "batch_size": dqn.batch_size, "against": args.against,
        "replay": {"env_steps": args.steps, "transitions": len(rb),
                   "mean_elements": round(statistics.fmean(p.n_elements for p in pages), 1),
                   "max_elements": max(p.n_elements for p in pages)},
        "old": stats["old"], "new": stats["new"],
        "ratio": round(stats["old"]["cpu_ms_mean"] / stats["new"]["cpu_ms_mean"], 2),
        "target_ms": TARGET_MS, "td_loss_max_abs_diff": max(diffs),
        "breakdown": {name: {k: round(statistics.median(v), 2) for k, v in p.items()} for name, p in parts.items()},
        "notes": NOTES,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "update_cost.json").write_text(json.dumps(result, indent=1) + "\n")
    write_markdown(result, out / "update_cost.md")
    print(json.dumps({k: result[k] for k in ("ratio", "td_loss_max_abs_diff")} |
                     {name: {k: v for k, v in result[name].items() if k != "cpu_ms_rounds"} for name in ("old", "new")}))


if __name__ == "__main__":
    main()
