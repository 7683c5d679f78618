"""New web forms as tasks: a user's HTML page plus a JSON spec of instruction and goal.

Spec format (see docs/forms.md and examples/forms/):

```json
{
  "name": "contact-form",
  "submit": "#send",
  "max_steps": 10,
  "instructions": [
    {"fields": [["name", "Ada Lovelace"], ["email", "ada@example.org"]],
     "utterance": "Send the form as Ada Lovelace, ada@example.org."}
  ],
  "goal": [
    {"selector": "#name", "check": "value", "field": "name"},
    {"selector": "#email", "check": "value", "field": "email"}
  ]
}
```

A goal item's ``equals`` defaults to the value of its ``field``. Episode ``seed`` picks one
instruction. The page is served in the same sandbox as bundled tasks, from its own folder.
Specs are validated (``form_spec.schema.json`` and its limits) by ``browser_env.form_spec``.
"""

from __future__ import annotations

import json
from pathlib import Path

from browser_env.form_spec import FormSpecError, load_form_spec
from browser_env.tasks import CLOCK_JS, TaskSpec, pages_root

__all__ = ["FormSpecError", "fill_task", "form_task", "load_form_spec"]

RUNTIME_JS = pages_root() / "core" / "runtime.js"
FORM_TASK_JS = Path(__file__).with_name("js") / "form_task.js"


def form_task(page: str | Path, spec_path: str | Path) -> TaskSpec:
    """A TaskSpec serving ``page`` (and its folder) with the spec's instruction and goal."""
    page = _page(page)
    return _task(page, load_form_spec(spec_path), success="the spec's goal holds when its submit element is clicked")


def fill_task(page: str | Path, fields: list[tuple[str, str]], submit: str | None, max_steps: int | None = None) -> TaskSpec:
    """A TaskSpec with no goal (``qweb fill``): the fields to fill, and the episode ends at a submission.

    The episode ends when ``submit`` (a CSS selector) is clicked or, with no selector, when a form
    of the page is submitted; else at the step limit (``3 * len(fields) + 2`` by default). Success
    means "submitted": with no goal items there is nothing else to hold.
    """
    if not fields:
        raise FormSpecError("qweb fill needs at least one --field KEY=VALUE")
    keys = [k for k, _ in fields]
    if len(set(keys)) != len(keys):
        raise FormSpecError(f"--field keys must be unique, got {keys}")
    spec = {"name": Path(page).stem, "submit": submit, "goal": [],
            "instructions": [{"fields": [list(f) for f in fields],
                              "utterance": "Fill in the form: " + ", ".join(f"{k} {v}" for k, v in fields) + "."}]}
    if max_steps is not None:
        spec["max_steps"] = int(max_steps)
    return _task(_page(page), spec, success="submitted: the submit element was clicked or a form was submitted")


def _page(page: str | Path) -> Path:
    page = Path(page).resolve()
    if not page.is_file():
        raise FormSpecError(f"form page {page} does not exist")
    return page


def _task(page: Path, spec: dict, success: str) -> TaskSpec:
    n_fields = max(len(i["fields"]) for i in spec["instructions"])
    data = "window.__qwebFormSpec = " + json.dumps(spec) + ";"
    return TaskSpec(
        name=spec.get("name", page.stem),
        page=page.name,
        root=page.parent,
        description=f"user form {page.name}",
        instruction=", ".join(k for k, _ in spec["instructions"][0]["fields"]),
        success=success,
        max_steps=int(spec.get("max_steps", 3 * n_fields + 2)),
        max_fields=n_fields,
        instruction_space=len(spec["instructions"]),
        source="form",
        mount="/form",
        label_names=True,
        init_scripts=(CLOCK_JS, RUNTIME_JS, data, FORM_TASK_JS),
        reload_on_reset=True,
    )
