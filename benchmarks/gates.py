"""The shallow-encoding gates of trained checkpoints: how much of each head the shallow part holds.

Usage: python benchmarks/gates.py --name NAME CKPT [CKPT ...] [--out results]

Equations 2 and 3 mix the deep and the shallow Q values as ``deep * (1 - sigmoid(g)) +
shallow * sigmoid(g)``: ``sigmoid(u)`` for the element head and ``sigmoid(v)`` for the field
head. A ``sigmoid(v)`` near 1 leaves the field choice to the shallow field value alone, which in
the paper's form (one value per field) is the same for every element. Writes ``OUT/NAME.json``
and ``OUT/NAME.md`` with, per checkpoint, both gates, the two shallow scales and its switches.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from trainers.run.checkpoint import load_policy


def gates(path: str) -> dict:
    """The gate row of one checkpoint (``trainers.run.checkpoint.CheckpointError`` if unusable)."""
    loaded = load_policy(path)
    model, config = loaded.model, loaded.config
    if not config.shallow:
        raise SystemExit(f"{path}: trained without --shallow, so it has no gates")
    return {
        "checkpoint": path,
        "gate_element": round(torch.sigmoid(model.gate_u).item(), 4),
        "gate_field": round(torch.sigmoid(model.gate_v).item(), 4),
        "shallow_element_scale": round(model.shallow_element_scale.item(), 4),
        "shallow_field_scale": round(model.shallow_field_scale.item(), 4),
        "shallow_pairs": bool(config.shallow_pairs),
    }


def main() -> None:
    """Read the checkpoints, write the report."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoints", nargs="+")
    ap.add_argument("--name", required=True, help="file name of the report in --out")
    ap.add_argument("--out", default="results")
    args = ap.parse_args()
    rows = [gates(c) for c in args.checkpoints]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{args.name}.json").write_text(json.dumps(rows, indent=2) + "\n")
    lines = [
        "# Shallow-encoding gates of trained checkpoints",
        "",
        f"`python benchmarks/gates.py --name {args.name} --out {args.out} {' '.join(args.checkpoints)}`",
        "",
        "sigmoid(u) weighs the shallow element Q (equation 2), sigmoid(v) the shallow field Q (equation 3);"
        " 1 - sigmoid is the deep part's weight.",
        "",
        "| checkpoint | sigmoid(u), element | sigmoid(v), field | shallow element scale | shallow field scale"
        " | --shallow-pairs |",
        "|---|---|---|---|---|---|",
    ]
    lines += [f"| {r['checkpoint']} | {r['gate_element']} | {r['gate_field']} | {r['shallow_element_scale']} | "
              f"{r['shallow_field_scale']} | {'yes' if r['shallow_pairs'] else 'no'} |" for r in rows]
    (out / f"{args.name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[-len(rows) - 2:]))


if __name__ == "__main__":
    main()
