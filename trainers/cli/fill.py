"""``qweb fill``: a checkpoint fills a page that has no goal spec, and what it did is written down.

The page is served in the same sandbox as every task. The fields are the instruction; the episode
ends at the submit click (``--submit SELECTOR``), at a form submission of the page, or at the step
limit. The output folder holds the recording of ``qweb record`` (a screenshot per step,
``trace.jsonl``, ``report.html``) and ``fill.json``: every action in words, and whether the page
was submitted.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from trainers.cli.arg_types import element_cap, episode_seed, int_in
from trainers.cli.common import CAP_HELP, make_policy, page_kwargs_for
from trainers.run.out_folder import claim_out_folder

HELP = "fill a page with no goal spec: --field KEY=VALUE, ends at the submit click"
"""The line ``qweb --help`` shows for this command."""


def field_pair(text: str) -> tuple[str, str]:
    """An argparse type: ``KEY=VALUE`` (the value may hold ``=`` and be empty; the key may not)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    return key.strip(), value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``qweb fill``."""
    parser.add_argument("--form", required=True, help="the page to fill (HTML; its folder is served with it)")
    parser.add_argument("--field", dest="fields", type=field_pair, action="append", required=True, metavar="KEY=VALUE",
                        help="an instruction field, e.g. --field username=alice (repeat for each field)")
    parser.add_argument("--policy", required=True, help="pretrained:NAME or a checkpoint (or oracle/random, to try the page)")
    parser.add_argument("--submit", help="CSS selector of the submit control (default: the page's own form submission)")
    parser.add_argument("--max-steps", type=int_in(ge=1, le=1000), help="step limit (default: 3 per field + 2)")
    parser.add_argument("--avoid-loops", action="store_true",
                        help="act without repeating an action in a page state it has been in this episode")
    parser.add_argument("--out", required=True, help="output folder (fill.json, index.html, episode_000/)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the fill already in --out (only files qweb wrote there are deleted)")
    parser.add_argument("--seed", type=episode_seed, default=0, help="episode seed (default: 0)")
    parser.add_argument("--element-cap", type=element_cap, default=None, help=CAP_HELP)


def run(args: argparse.Namespace) -> int:
    """Fill the page once with the policy; print what it did. Returns the exit status."""
    from browser_env.env import WebEnv
    from browser_env.forms import fill_task
    from trainers.evaluation.record import record

    task = fill_task(args.form, args.fields, args.submit, args.max_steps)  # refused before the folder is touched
    policy = make_policy(args.policy, args.avoid_loops)
    with claim_out_folder(args.out, "fill", overwrite=args.overwrite) as out:
        env = WebEnv(task, **page_kwargs_for(policy, args.element_cap))
        try:
            result = record(env, policy, 1, out, seed=args.seed)[0]
        finally:
            env.close()
        folder = Path(out) / result["folder"]
        steps = [json.loads(line) for line in (folder / "trace.jsonl").read_text().splitlines()]
        summary = {
            "form": str(Path(args.form).resolve()), "fields": dict(args.fields), "policy": args.policy,
            "submit": args.submit, "submitted": bool(result["success"]), "steps": result["steps"],
            "actions": [row["action_text"] for row in steps], "report": str(folder / "report.html"),
        }
        (Path(out) / "fill.json").write_text(json.dumps(summary, indent=1))
    for i, text in enumerate(summary["actions"]):
        print(f"{i:2d}. {text}")
    ending = "submitted" if summary["submitted"] else f"not submitted (stopped at the step limit, {task.max_steps})"
    print(f"{task.name}: {ending} after {summary['steps']} steps; report: {summary['report']}")
    return 0
