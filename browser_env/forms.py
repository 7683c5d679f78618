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
"""

from __future__ import annotations

import json
from pathlib import Path

from browser_env.tasks import CLOCK_JS, TaskSpec, pages_root

RUNTIME_JS = pages_root() / "core" / "runtime.js"
FORM_TASK_JS = Path(__file__).with_name("js") / "form_task.js"
CHECKS = {"clicked", "value", "checked", "selected", "text", "class", "attr"}


class FormSpecError(ValueError):
    """A form spec that cannot be used, with what is wrong."""


def load_form_spec(path: str | Path) -> dict:
    """Read and validate a form spec.

    Raises:
        FormSpecError: naming the file and the problem.
    """
    path = Path(path)
    try:
        spec = json.loads(path.read_text())
    except OSError as exc:
        raise FormSpecError(f"form spec {path}: cannot read it ({exc.strerror})") from exc
    except json.JSONDecodeError as exc:
        raise FormSpecError(f"form spec {path} is not valid JSON: {exc}") from exc
    if not isinstance(spec, dict):
        raise FormSpecError(f"form spec {path} must be a JSON object")
    missing = [k for k in ("submit", "instructions", "goal") if k not in spec]
    if missing:
        raise FormSpecError(f"form spec {path} lacks {', '.join(missing)} (see docs/forms.md)")
    if not spec["instructions"] or not isinstance(spec["instructions"], list):
        raise FormSpecError(f"form spec {path}: instructions must be a non-empty list")
    keys = None
    for i, ins in enumerate(spec["instructions"]):
        fields = ins.get("fields") if isinstance(ins, dict) else None
        if not fields or not all(isinstance(kv, list) and len(kv) == 2 for kv in fields):
            raise FormSpecError(f"form spec {path}: instructions[{i}].fields must be a list of [key, value] pairs")
        ins.setdefault("utterance", ", ".join(f"{k}: {v}" for k, v in fields))
        keys = keys or {k for k, _ in fields}
    for i, g in enumerate(spec["goal"]):
        if not isinstance(g, dict) or "selector" not in g or g.get("check") not in CHECKS:
            raise FormSpecError(
                f"form spec {path}: goal[{i}] needs a selector and a check among {', '.join(sorted(CHECKS))}"
            )
        if "equals" not in g and g["check"] == "value" and g.get("field") not in keys:
            raise FormSpecError(f"form spec {path}: goal[{i}] has no equals and its field {g.get('field')!r} is not a key")
    return spec


def form_task(page: str | Path, spec_path: str | Path) -> TaskSpec:
    """A TaskSpec serving ``page`` (and its folder) with the spec's instruction and goal."""
    page = Path(page).resolve()
    if not page.is_file():
        raise FormSpecError(f"form page {page} does not exist")
    spec = load_form_spec(spec_path)
    n_fields = max(len(i["fields"]) for i in spec["instructions"])
    data = "window.__qwebFormSpec = " + json.dumps(spec) + ";"
    return TaskSpec(
        name=spec.get("name", page.stem),
        page=page.name,
        root=page.parent,
        description=f"user form {page.name}",
        instruction=", ".join(k for k, _ in spec["instructions"][0]["fields"]),
        success="the spec's goal holds when its submit element is clicked",
        max_steps=int(spec.get("max_steps", 3 * n_fields + 2)),
        max_fields=n_fields,
        instruction_space=len(spec["instructions"]),
        source="form",
        mount="/form",
        init_scripts=(CLOCK_JS, RUNTIME_JS, data, FORM_TASK_JS),
        reload_on_reset=True,
    )
