"""Make a shipped policy (``--policy pretrained:NAME``) from a preset's trained seed, and record its result.

Usage: python benchmarks/ship_pretrained.py NAME --preset PRESET [--seed 0] [--runs runs/presets]
                                            [--validation 100] [--episodes 100]

The run ``RUNS/PRESET/seed-SEED`` (``benchmarks/run.py PRESET --seeds SEED`` trains it) gives its
``best.pt``, chosen on the validation block. ``qweb export`` writes it twice, in half and in full
precision, and both are scored on ``--validation`` episodes of the validation block: half is shipped
unless it scores lower there. The shipped file alone is then scored once on ``--episodes`` episodes
of the test block (kept with its digest, as run.py keeps a row's), and ``trainers/pretrained/index.json``
gets its entry: file, task, preset and seed, both validation scores, the test result, size and the
command. Nothing here looks at the test block before the choice is made.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from run import read_test_once  # benchmarks/run.py, beside this script

from browser_env import env_id
from trainers.evaluation.bench import machine
from trainers.evaluation.experiment import evaluate_greedy
from trainers.presets import load_preset
from trainers.pretrained import FOLDER, INDEX
from trainers.run.checkpoint import load_checkpoint
from trainers.run.export import export_policy
from trainers.run.integrity import file_sha256
from trainers.run.seeding import test_seed, validation_seed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("name")
    ap.add_argument("--preset", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--runs", default="runs/presets")
    ap.add_argument("--validation", type=int, default=100, help="validation episodes per precision (default: 100)")
    ap.add_argument("--episodes", type=int, default=100, help="test episodes of the shipped file (default: 100)")
    args = ap.parse_args(argv)
    run = Path(args.runs) / args.preset / f"seed-{args.seed}"
    best = run / "best.pt"
    if not best.is_file():
        raise SystemExit(f"ship_pretrained: no {best}; train it first: python benchmarks/run.py {args.preset} "
                         f"--seeds {args.seed}")
    files = {"half": FOLDER / f"{args.name}.pt", "full": run / f"{args.name}.full.pt"}
    infos = {kind: export_policy(best, path, half=kind == "half") for kind, path in files.items()}
    task = infos["half"]["task"]
    val = {kind: evaluate_greedy(env_id(task), path, args.validation, validation_seed(0))["success_rate"]
           for kind, path in files.items()}
    kind = "half" if val["half"] >= val["full"] else "full"
    shipped = FOLDER / f"{args.name}.pt"
    if kind == "full":
        files["full"].replace(shipped)
    kept = run / f"ship-{args.name}"  # its own test.json: best.pt's (run.py's row) stays as it is
    kept.mkdir(exist_ok=True)
    test = read_test_once(kept, shipped, lambda: evaluate_greedy(env_id(task), shipped, args.episodes, test_seed(0),
                                                                per_episode=True), args.episodes)
    trained_by = (load_checkpoint(best).extra.get("run") or {}).get("preset_version")
    now = load_preset(args.preset).version
    index = json.loads(INDEX.read_text()) if INDEX.exists() else {"policies": {}}
    index["policies"][args.name] = {
        "file": shipped.name, "task": task, "preset": args.preset, "preset_version": trained_by, "seed": args.seed,
        "precision": kind,
        **({"note": f"trained by version {trained_by} of the preset; the file is now version {now}"}
           if trained_by != now else {}),
        "words": infos[kind]["words"], "bytes": shipped.stat().st_size, "sha256": file_sha256(shipped),
        "validation": {k: round(v, 3) for k, v in val.items()}, "validation_episodes": args.validation,
        "test": f"{100 * test['success_rate']:.0f}% on {args.episodes} test-block episodes",
        "test_success": test["success_rate"], "machine": machine(),
        "command": f"python benchmarks/ship_pretrained.py {args.name} --preset {args.preset} --seed {args.seed} "
                   f"--runs {args.runs}",
    }
    INDEX.write_text(json.dumps(index, indent=1) + "\n")
    print(f"pretrained:{args.name}: {kind} precision ({val}), {shipped.stat().st_size / 1e6:.2f} MB, "
          f"test {100 * test['success_rate']:.0f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
