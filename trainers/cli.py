"""The ``qweb`` command line: tasks, presets, config, eval, show, demo, train, record, bench."""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import sys
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

from tqdm import tqdm

from trainers.cli_types import element_cap, env_steps, episode_seed, nonneg_int, positive_int, probability, run_seed
from trainers.seeding import TEST_SEED_BASE

logger = logging.getLogger(__name__)


def _make_env(task: str | None, form: str | None = None, spec: str | None = None, **kwargs):  # noqa: ANN202
    """The env of a task id, or of a user form page with its spec."""
    if form is not None or spec is not None:
        if form is None or spec is None:
            raise ValueError("--form and --spec go together: the page and its JSON spec")
        from browser_env.env import WebEnv
        from browser_env.forms import form_task

        return WebEnv(form_task(form, spec), **kwargs)
    if task is None:
        raise ValueError("say which task: --task T, or --form page.html --spec spec.json")
    from browser_env import make_env

    return make_env(task, **kwargs)


def make_policy(spec: str, avoid_loops: bool = False):  # noqa: ANN201 - a rollout.Policy
    """``oracle``, ``random`` or a checkpoint path (``avoid_loops``: act with the loop memory)."""
    from trainers.rollout import OraclePolicy, RandomPolicy

    if spec == "oracle":
        return OraclePolicy()
    if spec == "random":
        return RandomPolicy()
    path = Path(spec)
    if not path.exists():
        raise ValueError(f"--policy must be oracle, random or an existing checkpoint file; {spec!r} is none of these")
    from trainers.train_cli import make_checkpoint_policy

    return make_checkpoint_policy(path, avoid_loops=avoid_loops)


def cmd_tasks(args: argparse.Namespace) -> int:
    """List the tasks."""
    from browser_env.tasks import all_tasks

    tasks = [t.to_dict() for t in all_tasks().values()]
    if args.json:
        print(json.dumps(tasks, indent=2))
        return 0
    w = max(len(t["name"]) for t in tasks) + 1
    print(f"{'task':{w}} {'steps':>5} {'fields':>6} {'instructions':>14}  success")
    for t in tasks:
        space = "?" if t["instruction_space"] is None else f"{t['instruction_space']:,}"
        print(f"{t['name']:{w}} {t['max_steps']:>5} {t['max_fields']:>6} {space:>14}  {t['success']}")
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    """Evaluate a policy; with --json print one JSON object."""
    from trainers.rollout import run_episodes

    policy = make_policy(args.policy, avoid_loops=args.avoid_loops)
    env = _make_env(args.task, args.form, args.spec, element_cap=args.element_cap)
    try:
        if args.warm_start_p:
            _check_warm_start(env, args.seed)
        with tqdm(total=args.episodes, desc=f"eval {env.unwrapped.task.name}", unit="ep", disable=None, file=sys.stderr) as bar:
            seen = {"episodes": 0, "wins": 0}

            def tick(row: dict) -> None:
                seen["episodes"] += 1
                seen["wins"] += row["success"]
                bar.update(1)
                bar.set_postfix(success=f"{seen['wins'] / seen['episodes']:.2f}")

            warm = {"warm_start_p": args.warm_start_p} if args.warm_start_p else None
            result = run_episodes(env, policy, args.episodes, args.seed, on_episode=tick, reset_options=warm)
    finally:
        env.close()
    if args.policy not in ("oracle", "random"):
        result["policy"] = str(args.policy)
    if args.warm_start_p:
        result["warm_start_p"] = args.warm_start_p
        rows = result["per_episode"]
        result["success_by_start"] = success_by(rows, lambda r: f"{r['potential_start']:.3f}")
        result["success_by_missing"] = success_by(rows, lambda r: ",".join(r["missing_start"]) or "none")
    if args.json:
        print(json.dumps(result))
        return 0
    print(
        f"{result['task']}: policy {result['policy']}, {result['episodes']} episodes, "
        f"success {result['success_rate']:.3f}, mean reward {result['mean_reward']:.3f}, "
        f"mean steps {result['mean_steps']:.2f}"
    )
    for start, row in result.get("success_by_start", {}).items():
        print(f"  goal items held at reset {float(start):.0%}: {row['episodes']} episodes, success {row['success_rate']:.3f}")
    for missing, row in result.get("success_by_missing", {}).items():
        print(f"  missing at reset {missing}: {row['episodes']} episodes, success {row['success_rate']:.3f}")
    return 0


def _check_warm_start(env, seed: int) -> None:  # noqa: ANN001 - a QWebEnv
    """Refuse ``--warm-start-p`` for a task whose oracle has nothing to pre-solve (no goal items)."""
    _, info = env.reset(seed=seed)
    if not any(not g.get("terminal") for g in info.get("goal") or []):
        raise ValueError(f"--warm-start-p needs goal items for the oracle to pre-solve, and {env.unwrapped.task.name} "
                         "has none (official MiniWoB++ pages have no oracle)")


def success_by(rows: list[dict], key: Callable[[dict], str]) -> dict[str, dict]:
    """Episodes and success rate of the rows grouped by ``key(row)``, in key order."""
    groups: dict[str, list[bool]] = {}
    for r in rows:
        groups.setdefault(key(r), []).append(bool(r["success"]))
    return {k: {"episodes": len(v), "success_rate": sum(v) / len(v)} for k, v in sorted(groups.items())}


def cmd_show(args: argparse.Namespace) -> int:
    """Save a screenshot of one episode's first page (or after the oracle's steps)."""
    env = _make_env(args.task, args.form, args.spec)
    try:
        obs, info = env.reset(seed=args.seed)
        for _ in range(args.oracle_steps):
            action = env.unwrapped.oracle_action()
            if action is None:
                break
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        out = Path(args.screenshot)
        out.parent.mkdir(parents=True, exist_ok=True)
        env.unwrapped.page.screenshot(path=str(out))
    finally:
        env.close()
    print(f"{env.unwrapped.task.name} seed {args.seed}: {obs['utterance']}")
    print("fields: " + ", ".join(f"{f['key']}={f['value']!r}" for f in obs["fields"]))
    print(f"screenshot: {out}")
    return 0


def cmd_presets(args: argparse.Namespace) -> int:
    """List the presets with the result each reproduces."""
    from trainers.presets import list_presets, load_preset

    rows = [load_preset(name) for name in list_presets()]
    if args.json:
        print(json.dumps([{"name": p.name, "version": p.version, "task": p.task, "steps": p.run["steps"],
                           "description": p.description, "reproduces": p.reproduces} for p in rows], indent=1))
        return 0
    w = max(len(p.name) for p in rows) + 1
    print(f"{'preset':{w}} {'steps':>7}  what it trains; the result it reproduces")
    for p in rows:
        print(f"{p.name:{w}} {p.run['steps']:>7}  {p.description}")
        if p.reproduces:
            print(f"{'':{w}} {'':>7}    {p.reproduces}")
    return 0


def cmd_config(args: argparse.Namespace) -> int:
    """Print a preset resolved (``extends`` merged, ``--set`` applied), every key with its value."""
    import dataclasses

    from trainers.train_spec import fresh_spec

    spec = fresh_spec(preset=args.preset, sets=tuple(args.sets))
    print(f"# preset {args.preset}" + (f" with --set {' '.join(args.sets)}" if args.sets else ""))
    print("# every key can be changed with qweb train --set TABLE.KEY=VALUE")
    print(f"\n[run]\ntask = {json.dumps(spec.task)}\nsteps = {spec.steps}\ntrainer = {json.dumps(spec.trainer)}")
    print(f"element_cap = {spec.element_cap}")
    if spec.init_from:
        print(f"init_from = {json.dumps(spec.init_from)}")
    for table, cfg in spec.configs.items():
        print(f"\n[{table}]")
        for key, value in dataclasses.asdict(cfg).items():
            print(f"{key} = {json.dumps(value)}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """The README's main job: train on a bundled task, evaluate, record an episode."""
    from trainers.demo import run_demo

    return run_demo(args)


def _add_task_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--task", help="task id (see `qweb tasks`)")
    p.add_argument("--form", help="a user form page (HTML) to run instead of a task; needs --spec")
    p.add_argument("--spec", help="the form's JSON spec: instruction fields, goal, submit (docs/forms.md)")


class _Parser(argparse.ArgumentParser):
    """An argument parser whose refusals are one line (``qweb X: error: ...``, exit status 2), as the others are."""

    def error(self, message: str) -> NoReturn:
        """Print one line and exit 2 (``--help`` shows the usage)."""
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    ap = _Parser(prog="qweb", description="Train and evaluate QWeb agents on real web pages.")
    ap.add_argument("-v", "--verbose", action="store_true", help="log at INFO level")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("tasks", help="list the tasks")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_tasks)

    p = sub.add_parser("presets", help="list the presets (one per results row)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_presets)

    p = sub.add_parser("config", help="show a preset's resolved config")
    config_sub = p.add_subparsers(dest="config_command", required=True)
    show = config_sub.add_parser("show", help="print PRESET resolved, every key with its value")
    show.add_argument("preset", metavar="PRESET")
    show.add_argument("--set", dest="sets", action="append", default=[], metavar="TABLE.KEY=VALUE",
                      help="an override, as qweb train takes it")
    show.set_defaults(func=cmd_config)

    p = sub.add_parser("eval", help="evaluate a policy (oracle, random or a checkpoint)")
    _add_task_arguments(p)
    p.add_argument("--policy", default="oracle", help="oracle, random, or a checkpoint path")
    p.add_argument("--avoid-loops", action="store_true",
                   help="a checkpoint acts without repeating an action in a page state it has been in this episode "
                   "(on anyway when it was trained with --avoid-loops)")
    p.add_argument("--episodes", type=positive_int, default=100, help="episodes to run (default: 100)")
    p.add_argument("--seed", type=episode_seed, default=TEST_SEED_BASE,
                   help=f"episode i uses seed SEED+i (default: {TEST_SEED_BASE}, the test block, which no training "
                   "or validation episode uses)")
    p.add_argument("--element-cap", type=element_cap, default=100, help="most DOM elements observed (default: 100)")
    p.add_argument("--warm-start-p", type=probability, default=0.0, metavar="P",
                   help="start each episode warm-started: the oracle pre-solves each goal item with probability P "
                   "(the warm-start curriculum); success is also given by the share held at reset")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_eval)

    p = sub.add_parser("show", help="screenshot one episode's page")
    _add_task_arguments(p)
    p.add_argument("--seed", type=episode_seed, default=0, help="the episode's seed (default: 0)")
    p.add_argument("--screenshot", required=True, help="PNG file to write")
    p.add_argument("--oracle-steps", type=nonneg_int, default=0, help="let the oracle act this many steps first")
    p.set_defaults(func=cmd_show)

    p = sub.add_parser("demo", help="the quick-start main job: train, evaluate, record")
    p.add_argument("--task", default="enter-password")
    p.add_argument("--steps", type=env_steps, default=4000, help="training env steps (default: 4000)")
    p.add_argument("--out", default="runs/demo",
                   help="demo folder: train/ (the run), eval.json, record/; a demo folder there is continued")
    p.add_argument("--episodes", type=positive_int, default=100, help="held-out evaluation episodes (default: 100)")
    p.add_argument("--seed", type=run_seed, default=0, help="the training run's seed (default: 0)")
    p.add_argument("train_args", nargs=argparse.REMAINDER, help="more `qweb train` options after --")
    p.set_defaults(func=cmd_demo)

    _add_optional(sub, "trainers.train_cli", "train", "add_train_arguments", "run_train", "train a QWeb agent")
    _add_optional(sub, "trainers.train_cli", "record", "add_record_arguments", "run_record", "record episodes")
    _add_optional(sub, "trainers.bench", "bench", "add_bench_arguments", "run_bench", "measure env speed")
    _add_optional(sub, "trainers.inet_cli", "train-inet", "add_train_inet_arguments", "run_train_inet",
                  "train the INET instructor (MetaQWeb, section 5.1)")
    _add_optional(sub, "trainers.inet_cli", "eval-inet", "add_eval_inet_arguments", "run_eval_inet",
                  "evaluate an INET checkpoint on generated instructions")
    return ap


def _add_optional(sub, module: str, name: str, add: str, run: str, help_text: str) -> None:  # noqa: ANN001
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name != module:  # a real error inside the module: let it show
            raise
        logger.debug("%s unavailable: %s", name, exc)
        return
    p = sub.add_parser(name, help=help_text)
    getattr(mod, add)(p)
    p.set_defaults(func=getattr(mod, run))


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``qweb`` console script."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    from browser_env.browser import BrowserNotFoundError
    from browser_env.session import PageScriptError
    from browser_env.tasks import UnknownTaskError

    try:
        return int(args.func(args) or 0)
    except (UnknownTaskError, PageScriptError, BrowserNotFoundError, ValueError, OSError) as exc:
        print(f"qweb: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("qweb: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
