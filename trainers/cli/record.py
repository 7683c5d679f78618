"""``qweb record``: episodes of a policy with a screenshot per step, traces and an HTML report."""

from __future__ import annotations

import argparse
from pathlib import Path

from trainers.cli.arg_types import element_cap, episode_seed, int_in
from trainers.cli.common import CAP_HELP, add_task_arguments, make_env, make_policy, page_kwargs_for
from trainers.evaluation.policy import GreedyPolicy
from trainers.run.out_folder import claim_out_folder

HELP = 'record episodes'
"""The line ``qweb --help`` shows for this command."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``qweb record``."""
    add_task_arguments(parser)
    parser.add_argument("--policy", required=True, help="oracle, random, pretrained:NAME or a checkpoint path")
    parser.add_argument("--avoid-loops", action="store_true",
                        help="a checkpoint acts without repeating an action in a page state it has been in this episode")
    parser.add_argument("--episodes", type=int_in(ge=1, le=1000), default=3, help="episodes to record (default: 3)")
    parser.add_argument("--out", required=True, help="output folder (index.html and one episode_NNN folder per episode)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the recording already in --out: the files qweb wrote there are deleted first, "
                        "any other file is left alone")
    parser.add_argument("--seed", type=episode_seed, default=0, help="episode i uses seed SEED+i (default: 0)")
    parser.add_argument("--element-cap", type=element_cap, default=None, help=CAP_HELP)


def run(args: argparse.Namespace) -> int:
    """Record episodes with screenshots, traces and HTML reports. Returns the exit status."""
    from browser_env.forms import load_form_spec
    from browser_env.tasks import get_task
    from trainers.evaluation.record import record

    # An unknown task, a missing page or a bad spec is refused before the folder is touched.
    if args.form is not None or args.spec is not None:
        if args.form is None or args.spec is None:
            raise ValueError("--form and --spec go together: the page and its JSON spec")
        if not Path(args.form).is_file():
            raise ValueError(f"--form {args.form}: no such file")
        load_form_spec(args.spec)
    elif args.task is None:
        raise ValueError("say which task: --task T, or --form page.html --spec spec.json")
    else:
        get_task(args.task)
    policy = make_policy(args.policy, args.avoid_loops)
    with claim_out_folder(args.out, "record", overwrite=args.overwrite) as out:
        env = make_env(args.task, args.form, args.spec, **page_kwargs_for(policy, args.element_cap))
        name = env.unwrapped.task.name
        try:
            results = record(env, policy, args.episodes, out, seed=args.seed)
        finally:
            env.close()
    wins = sum(r["success"] for r in results)
    kind = "greedy checkpoint" if isinstance(policy, GreedyPolicy) else args.policy
    print(f"{name}: recorded {len(results)} episodes of {kind} ({wins} successes) in {args.out}")
    print(f"open {Path(args.out) / 'index.html'}")
    return 0
