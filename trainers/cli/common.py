"""What several commands share: the env of --task or --form/--spec, the --policy parser, the argument helpers."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import NoReturn

from trainers.evaluation.policy import GreedyPolicy, make_checkpoint_policy
from trainers.evaluation.rollout import OraclePolicy, Policy, RandomPolicy


def make_env(task: str | None, form: str | None = None, spec: str | None = None, **kwargs: object):  # noqa: ANN201 - a gymnasium env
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


def make_policy(spec: str, avoid_loops: bool = False) -> Policy:
    """``oracle``, ``random``, ``pretrained:NAME`` or a checkpoint path (``avoid_loops``: act with the loop memory)."""
    if spec == "oracle":
        return OraclePolicy()
    if spec == "random":
        return RandomPolicy()
    if spec.startswith("pretrained:"):
        from trainers.pretrained import resolve

        return make_checkpoint_policy(resolve(spec), avoid_loops=avoid_loops)
    path = Path(spec)
    if not path.exists():
        raise ValueError(f"--policy must be oracle, random, pretrained:NAME or an existing checkpoint file; {spec!r} is "
                         "none of these")
    return make_checkpoint_policy(path, avoid_loops=avoid_loops)


CAP_HELP = "most DOM elements observed (default: as the checkpoint's run observed them; 100 for oracle and random)"


def page_kwargs_for(policy: Policy, cap: int | None) -> dict[str, object]:
    """The env arguments a policy's pages are made with (``--element-cap`` overrides the cap).

    A checkpoint's pages are observed as its run observed them (``run.element_cap``,
    ``run.label_names``); other policies' at 100 elements.
    """
    if isinstance(policy, GreedyPolicy):
        return policy.page_kwargs(cap)
    return {"element_cap": cap if cap is not None else 100}


def add_task_arguments(p: argparse.ArgumentParser) -> None:
    """--task, or --form with --spec: what to run."""
    p.add_argument("--task", help="task id (see `qweb tasks`)")
    p.add_argument("--form", help="a user form page (HTML) to run instead of a task; needs --spec")
    p.add_argument("--spec", help="the form's JSON spec: instruction fields, goal, submit (docs/forms.md)")


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose refusals are one line (``qweb X: error: ...``, exit status 2), as the others are."""

    def error(self, message: str) -> NoReturn:
        """Print one line and exit 2 (``--help`` shows the usage)."""
        self.exit(2, f"{self.prog}: error: {message}\n")
