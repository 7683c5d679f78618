"""``qweb export``: a checkpoint cut to what evaluation reads, small enough to ship (``trainers.run.export``)."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "write a small evaluation-only copy of a checkpoint (online net, trimmed vocabulary, half precision)"
"""The line ``qweb --help`` shows for this command."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of ``qweb export``."""
    p.add_argument("--policy", required=True, help="the checkpoint to export (a best.pt or checkpoint.pt)")
    p.add_argument("--out", required=True, help="the file to write (refused when it exists, unless --overwrite)")
    p.add_argument("--full-precision", action="store_true", help="keep float32 weights (default: half precision)")
    p.add_argument("--overwrite", action="store_true", help="replace --out when it exists")


def run(args: argparse.Namespace) -> int:
    """Export the checkpoint; print what was kept and the sizes."""
    from trainers.run.export import export_policy

    out = Path(args.out)
    if out.exists() and not args.overwrite:
        raise ValueError(f"--out {out} exists; pass --overwrite to replace it")
    if Path(args.policy).resolve() == out.resolve():
        raise ValueError("--out must not be the checkpoint itself")
    info = export_policy(args.policy, out, half=not args.full_precision)
    print(f"{info['task']}: {info['words']} words, {'half' if info['half'] else 'full'} precision; "
          f"{info['source_bytes'] / 1e6:.2f} MB -> {info['bytes'] / 1e6:.2f} MB: {out}")
    return 0
