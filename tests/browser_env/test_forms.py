"""User forms with a JSON spec run in the same sandboxed environment."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from browser_env.env import WebEnv
from browser_env.forms import FormSpecError, form_task, load_form_spec
from browser_env.session import PageScriptError
from trainers.evaluation.rollout import OraclePolicy, RandomPolicy, run_episodes

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "forms"


@pytest.fixture
def form_dir(tmp_path):
    shutil.copy(EXAMPLES / "contact.html", tmp_path / "contact.html")
    shutil.copy(EXAMPLES / "contact.json", tmp_path / "contact.json")
    return tmp_path


@pytest.mark.browser
def test_oracle_fills_the_example_form_and_random_does_not(form_dir):
    env = WebEnv(form_task(form_dir / "contact.html", form_dir / "contact.json"))
    try:
        assert run_episodes(env, OraclePolicy(), 6, seed=0)["success_rate"] == 1.0
        assert run_episodes(env, RandomPolicy(), 10, seed=0)["success_rate"] < 0.5
        obs, info = env.reset(seed=2)
        assert {f["key"] for f in obs["fields"]} == {"name", "email"}
        # Submitting does not navigate (the form's action would leave the page).
        submit = next(i for i, e in enumerate(obs["elements"]) if e["id"] == "send")
        _, r, term, _, info = env.step({"element": submit, "kind": 0, "field": 0})
        assert term and r == -1.0 and "navigated" not in info
    finally:
        env.close()


@pytest.mark.browser
def test_selector_that_matches_nothing_is_a_clear_error(form_dir):
    spec = json.loads((form_dir / "contact.json").read_text())
    spec["goal"][0]["selector"] = "#no-such-input"
    (form_dir / "bad.json").write_text(json.dumps(spec))
    env = WebEnv(form_task(form_dir / "contact.html", form_dir / "bad.json"))
    try:
        with pytest.raises(PageScriptError, match="#no-such-input"):
            env.reset(seed=0)
    finally:
        env.close()


@pytest.mark.browser
def test_form_pages_cannot_read_outside_their_folder(form_dir):
    env = WebEnv(form_task(form_dir / "contact.html", form_dir / "contact.json"))
    try:
        env.reset(seed=0)
        got = env.page.evaluate("() => fetch('/form/../../etc/hostname').then(r => r.status).catch(() => 'blocked')")
        assert got == "blocked"
        got = env.page.evaluate("() => fetch('/form/contact.json').then(r => r.status).catch(() => 'blocked')")
        assert got == 200  # its own folder is served
    finally:
        env.close()


def _contact() -> dict:
    return json.loads((EXAMPLES / "contact.json").read_text())


def _at(spec: dict, where: str) -> tuple[dict | list, str | int]:
    """The container and key that ``where`` (dotted, list indices as numbers: ``goal.0.check``) names."""
    *parents, last = [int(k) if k.isdigit() else k for k in where.split(".")]
    for k in parents:
        spec = spec[k]
    return spec, last


def _set(where: str, value: object) -> Callable[[dict], None]:
    def change(spec: dict) -> None:
        node, key = _at(spec, where)
        node[key] = value

    return change


def _drop(where: str) -> Callable[[dict], None]:
    def change(spec: dict) -> None:
        node, key = _at(spec, where)
        del node[key]

    return change


PAIRS = [["name", "Ada"], ["email", "ada@example.org"]]

# (change to examples/forms/contact.json, where the message must point, what it must say).
# Before the spec had a schema each was a traceback or silently accepted, unless marked "was refused"
# (refused, in other words) or "was misreported" (refused for a wrong reason, e.g. "field 'name' is not a key").
BAD_SPECS = [
    pytest.param(_set("goal", 5), "goal", "expected a list, got a number", id="goal-is-a-number"),
    pytest.param(_set("goal.0.check", ["value"]), "goal[0].check", "expected a string, got a list", id="check-is-a-list"),
    pytest.param(_set("goal.0", "#name"), "goal[0]", "expected an object, got a string",
                 id="goal-item-is-a-string"),  # was refused
    pytest.param(_set("goal.0.check", "glows"), "goal[0].check", '"glows" is not one of', id="unknown-check"),  # was refused
    pytest.param(_drop("goal.0.selector"), "goal[0].selector", "missing", id="goal-without-selector"),  # was refused
    pytest.param(_set("goal.0.selector", ""), "goal[0].selector", "must not be empty", id="empty-selector"),
    pytest.param(_set("goal.0.selector", "#" + "x" * 1000), "goal[0].selector", "at most 1000", id="long-selector"),
    pytest.param(_set("goal", []), "goal", "must not be empty", id="empty-goal"),
    pytest.param(_set("goal", [{"selector": f"#f{i}", "check": "clicked"} for i in range(101)]), "goal", "at most 100",
                 id="goal-over-100-items"),
    pytest.param(_set("goal.0.equal", "Ada"), "goal[0].equal", "unknown key", id="unknown-goal-key"),
    pytest.param(_set("goal.0.equals", 42), "goal[0].equals", "got a number", id="equals-is-a-number"),
    pytest.param(_set("goal.0.equals", ["Ada", 7]), "goal[0].equals[1]", "expected a string", id="equals-list-with-a-number"),
    pytest.param(_set("goal.0.equals", [str(i) for i in range(101)]), "goal[0].equals", "at most 100", id="equals-over-100"),
    pytest.param(_set("goal.0", {"selector": "#agree", "check": "checked", "equals": "yes"}), "goal[0].equals",
                 "expected true or false, got a string (check 'checked')", id="checked-equals-a-string"),
    pytest.param(_set("goal.0", {"selector": "#send", "check": "clicked", "equals": False}), "goal[0].equals",
                 "not allowed (check 'clicked')", id="clicked-with-equals"),
    pytest.param(_set("goal.0", {"selector": "#name", "check": "attr", "equals": "x"}), "goal[0].name",
                 "missing (required for check 'attr')", id="attr-without-name"),
    pytest.param(_set("goal.0", {"selector": "#name", "check": "text"}), "goal[0]", "needs equals or field",
                 id="text-without-equals-or-field"),
    pytest.param(_set("goal.0.terminal", "yes"), "goal[0].terminal", "expected true or false", id="terminal-a-string"),
    pytest.param(_set("goal.0.field", "age"), "goal[0].field", "is not a key of instructions[0]",
                 id="field-not-a-key"),  # was refused
    pytest.param(_set("instructions.1.fields", [["name", "Alan Turing"]]), "goal[1].field",
                 '"email" is not a key of instructions[1]', id="field-missing-from-a-later-instruction"),
    pytest.param(_set("instructions.0.fields.0", [["name"], "Ada"]), "instructions[0].fields[0][0]",
                 "expected a string, got a list", id="field-key-is-a-list"),
    pytest.param(_set("instructions.0.fields.0", [1, "Ada"]), "instructions[0].fields[0][0]",
                 "expected a string, got a number", id="field-key-is-a-number"),  # was misreported
    pytest.param(_set("instructions.0.fields.0", ["", "Ada"]), "instructions[0].fields[0][0]", "must not be empty",
                 id="field-key-empty"),  # was misreported
    pytest.param(_set("instructions.0.fields.0", ["name", 42]), "instructions[0].fields[0][1]",
                 "expected a string, got a number", id="field-value-is-a-number"),
    pytest.param(_set("instructions.0.fields.0", ["name", "A" * 1001]), "instructions[0].fields[0][1]", "at most 1000",
                 id="field-value-too-long"),
    pytest.param(_set("instructions.0.fields.0", ["name", "Ada", "Lovelace"]), "instructions[0].fields[0]",
                 "has 3 items, expected a [key, value] pair", id="field-triple"),  # was refused
    pytest.param(_set("instructions.0.fields.1", ["name", "Bob"]), "instructions[0].fields[1][0]",
                 '"name" appears twice', id="field-key-twice"),  # was misreported
    pytest.param(_set("instructions.0.fields", []), "instructions[0].fields", "must not be empty", id="no-fields"),  # was refused
    pytest.param(_set("instructions.0.fields", [[f"k{i}", "v"] for i in range(51)]), "instructions[0].fields",
                 "at most 50", id="fields-over-50"),  # was misreported
    pytest.param(_set("instructions.0.fields", {"name": "Ada"}), "instructions[0].fields", "expected a list, got an object",
                 id="fields-an-object"),  # was refused
    pytest.param(_set("instructions.0", "Ada"), "instructions[0]", "expected an object, got a string",
                 id="instruction-a-string"),  # was refused
    pytest.param(_set("instructions.0.utterance", 7), "instructions[0].utterance", "expected a string",
                 id="utterance-a-number"),
    pytest.param(_set("instructions.0.utterance", "x" * 1001), "instructions[0].utterance", "at most 1000",
                 id="utterance-too-long"),
    pytest.param(_set("instructions.0.note", "hi"), "instructions[0].note", "unknown key", id="unknown-instruction-key"),
    pytest.param(_set("instructions", []), "instructions", "must not be empty", id="no-instructions"),  # was refused
    pytest.param(_set("instructions", {"fields": PAIRS}), "instructions", "expected a list, got an object",
                 id="instructions-an-object"),  # was refused
    pytest.param(_set("instructions", [{"fields": PAIRS}] * 10001), "instructions", "at most 10000",
                 id="instructions-over-10000"),
    pytest.param(_drop("submit"), "submit", "missing", id="no-submit"),  # was refused
    pytest.param(_set("submit", 3), "submit", "expected a string, got a number", id="submit-a-number"),
    pytest.param(_set("submit", ""), "submit", "must not be empty", id="submit-empty"),
    pytest.param(_set("name", "x" * 101), "name", "at most 100", id="name-too-long"),
    pytest.param(_set("name", "two\nlines"), "name", "must be one line", id="name-with-a-newline"),
    pytest.param(_set("name", "contact\n"), "name", "must be one line", id="name-ending-in-a-newline"),
    pytest.param(_set("name", ["contact"]), "name", "expected a string, got a list", id="name-a-list"),
    pytest.param(_set("max_steps", 0), "max_steps", "must be at least 1, got 0", id="max-steps-zero"),
    pytest.param(_set("max_steps", -5), "max_steps", "must be at least 1, got -5", id="max-steps-negative"),
    pytest.param(_set("max_steps", 10**12), "max_steps", "must be at most 1000", id="max-steps-huge"),
    pytest.param(_set("max_steps", 1e300), "max_steps", "must be at most 1000", id="max-steps-huge-float"),
    pytest.param(_set("max_steps", 2.5), "max_steps", "expected an integer, got 2.5", id="max-steps-fraction"),
    pytest.param(_set("max_steps", "10"), "max_steps", "expected an integer, got a string", id="max-steps-a-string"),
    pytest.param(_set("max_steps", True), "max_steps", "expected an integer, got a boolean", id="max-steps-true"),
    pytest.param(_set("max_step", 10), "max_step", "unknown key", id="unknown-top-level-key"),
]


@pytest.mark.parametrize("change, where, what", BAD_SPECS)
def test_bad_spec_is_one_line_naming_the_key(form_dir, change, where, what):
    spec = _contact()
    change(spec)
    (form_dir / "bad.json").write_text(json.dumps(spec))
    with pytest.raises(FormSpecError) as caught:
        load_form_spec(form_dir / "bad.json")
    message = str(caught.value)
    assert "\n" not in message and len(message) < 400, message
    assert message.startswith(f"form spec {form_dir / 'bad.json'}: {where}: "), message
    assert what in message, message


MIB = 1 << 20


def _contact_bytes(old: str, new: str) -> bytes:
    text = (EXAMPLES / "contact.json").read_text()
    assert old in text
    return text.replace(old, new, 1).encode()


# Spec files that cannot be read as a spec at all: (bytes, what the message says).
BAD_FILES = [
    pytest.param(b'{"name": ' + b"[" * 100_000 + b"]" * 100_000 + b"}", "nested too deeply", id="deep-list"),
    pytest.param(b'{"name": ' + b'{"a": ' * 50_000 + b"1" + b"}" * 50_001, "nested too deeply", id="deep-object"),
    pytest.param((EXAMPLES / "contact.json").read_bytes() + b" " * MIB, "larger than 1 MiB", id="over-1-mib"),
    pytest.param(_contact_bytes('"max_steps": 8', '"max_steps": ' + "9" * 5000), "5000 digits", id="5000-digit-number"),
    pytest.param(_contact_bytes('"max_steps": 8', '"max_steps": NaN'), "NaN is not JSON", id="nan"),
    pytest.param(_contact_bytes('"max_steps": 8', '"max_steps": 1e400'), "1e400 is out of range", id="float-overflow"),
    pytest.param(_contact_bytes('"contact-form"', '"caf\u00e9"').replace("\u00e9".encode(), b"\xe9"), "not UTF-8",
                 id="latin-1"),
    pytest.param(_contact_bytes('"submit": "#send"', '"submit": "#send", "submit": "#nope"'), 'key "submit" appears twice',
                 id="duplicate-key"),
    pytest.param(b"[]", "top level: expected an object, got a list", id="a-list"),  # was refused
    pytest.param(b"{", "not valid JSON", id="truncated"),  # was refused
]


@pytest.mark.parametrize("content, what", BAD_FILES)
def test_unusable_spec_file_is_one_line(form_dir, content, what):
    (form_dir / "bad.json").write_bytes(content)
    with pytest.raises(FormSpecError) as caught:
        load_form_spec(form_dir / "bad.json")
    message = str(caught.value)
    assert "\n" not in message and len(message) < 400, message
    assert message.startswith(f"form spec {form_dir / 'bad.json'}: "), message
    assert what in message, message


def test_every_key_of_the_format_at_its_limits_is_accepted(form_dir):
    spec = {
        "name": "n" * 100,
        "submit": "#send",
        "max_steps": 1000,
        "instructions": [{"fields": [[f"k{i}", "v" * 1000] for i in range(50)], "utterance": "u" * 1000}] * 3
        + [{"fields": [[f"k{i}", ""] for i in range(50)]}],
        "goal": [
            {"selector": "#name", "check": "value", "field": "k0", "name": "name"},
            {"selector": "#email", "check": "value", "equals": ["a", "b"]},
            {"selector": "#agree", "check": "checked", "equals": False, "terminal": False},
            {"selector": "#opt", "check": "selected", "field": "k1"},
            {"selector": "#send", "check": "clicked", "terminal": True},
            {"selector": "#msg", "check": "text", "equals": ""},
            {"selector": "#box", "check": "class", "field": "k2"},
            {"selector": "#name", "check": "attr", "name": "aria-label", "equals": "Name"},
        ],
    }
    (form_dir / "full.json").write_text(json.dumps(spec))
    assert load_form_spec(form_dir / "full.json")["instructions"][3]["utterance"].startswith("k0: , k1: ")
    task = form_task(form_dir / "contact.html", form_dir / "full.json")
    assert (task.max_steps, task.max_fields, task.instruction_space) == (1000, 50, 4)
    spec.update(max_steps=1)
    (form_dir / "full.json").write_text(json.dumps(spec))
    assert form_task(form_dir / "contact.html", form_dir / "full.json").max_steps == 1


def test_documented_spec_examples_are_valid(tmp_path):
    repo = EXAMPLES.parents[1]
    docs = ("docs/forms.md", "browser_env/forms.py")
    blocks = [re.findall(r"```json\n(.*?)```", (repo / doc).read_text(), re.S) for doc in docs]
    assert all(blocks), "docs/forms.md and the forms.py docstring each show a JSON spec"
    blocks = [b for found in blocks for b in found]
    for i, block in enumerate([*blocks, (EXAMPLES / "contact.json").read_text()]):
        (tmp_path / f"{i}.json").write_text(block)
        assert load_form_spec(tmp_path / f"{i}.json")["goal"]


def test_cli_refuses_a_bad_spec_in_one_line_before_the_browser(form_dir):
    spec = _contact()
    spec["goal"][0]["check"] = ["value"]
    (form_dir / "bad.json").write_text(json.dumps(spec))
    # No browser can start: a spec error must come first.
    env = {**os.environ, "QWEB_CHROMIUM": str(form_dir / "no-such-chromium")}
    out = subprocess.run([sys.executable, "-m", "trainers.cli.main", "eval", "--form", str(form_dir / "contact.html"),
                          "--spec", str(form_dir / "bad.json"), "--policy", "oracle", "--json"],
                         capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 2, out.stderr
    assert out.stdout == ""
    assert out.stderr.count("\n") == 1 and "goal[0].check: expected a string, got a list" in out.stderr, out.stderr


def test_unreadable_or_invalid_spec(form_dir):
    (form_dir / "broken.json").write_text("{")
    with pytest.raises(FormSpecError, match="not valid JSON"):
        load_form_spec(form_dir / "broken.json")
    with pytest.raises(FormSpecError, match="cannot read"):
        load_form_spec(form_dir / "missing.json")
    with pytest.raises(FormSpecError, match="does not exist"):
        form_task(form_dir / "nope.html", form_dir / "contact.json")


@pytest.mark.browser
@pytest.mark.parametrize("name", sorted(p.stem for p in EXAMPLES.glob("*.json")))
def test_every_example_form_is_solved_by_its_oracle_and_rarely_by_chance(name):
    # The hand-written forms (written apart from the form-family generator) are what a shipped
    # form filler is scored on: each spec must be solvable and not a coin toss.
    env = WebEnv(form_task(EXAMPLES / f"{name}.html", EXAMPLES / f"{name}.json"))
    try:
        n = len(load_form_spec(EXAMPLES / f"{name}.json")["instructions"])
        assert run_episodes(env, OraclePolicy(), n, 0)["success_rate"] == 1.0
        assert run_episodes(env, RandomPolicy(), 20, 0)["success_rate"] <= 0.15
    finally:
        env.close()


# Date and time boxes keep the browser's own format (yyyy-mm-dd, HH:MM) and reject partial values:
# the type action fills them as a keyboard user's segments do. The official enter-time asks for
# "8:04PM"; typed whole it left the box empty and every episode failed. (typed, box type, kept)
DATE_BOXES = {
    "us": ("03/15/2016", "date", "2016-03-15"), "iso": ("2016-3-5", "date", "2016-03-05"),
    "digits": ("03152016", "date", "2016-03-15"), "words": ("next tuesday", "date", ""), "time": ("14:30", "time", "14:30")}
TIME_BOXES = {
    "pm": ("8:04PM", "time", "20:04"), "am": ("12:15 am", "time", "00:15"), "h24": ("14:30", "time", "14:30"),
    "digits": ("0804PM", "time", "20:04"), "bad": ("25:00", "time", ""), "words": ("noon", "time", "")}


@pytest.mark.browser
@pytest.mark.parametrize("boxes", [DATE_BOXES, TIME_BOXES], ids=["date", "time"])
def test_a_date_or_time_box_takes_its_value_as_a_keyboard_user_types_it(tmp_path, boxes):
    html = "".join(f'<input type="{kind}" id="{k}">' for k, (_, kind, _) in boxes.items())
    page = f'<html><body><form>{html}<button id="go" type="button">Go</button></form></body></html>'
    first, (_, _, first_kept) = next(iter(boxes.items()))
    (tmp_path / "boxes.html").write_text(page)
    (tmp_path / "boxes.json").write_text(json.dumps({
        "name": "boxes", "submit": "#go", "max_steps": 8,
        "instructions": [{"fields": [[k, v] for k, (v, _, _) in boxes.items()], "utterance": "Fill in the boxes."}],
        "goal": [{"selector": f"#{first}", "check": "value", "equals": first_kept}]}))
    env = WebEnv(form_task(tmp_path / "boxes.html", tmp_path / "boxes.json"))
    try:
        obs, _ = env.reset(seed=0)
        keys = [f["key"] for f in obs["fields"]]
        for key in boxes:
            box = next(i for i, e in enumerate(obs["elements"]) if e["id"] == key)
            obs, _, terminated, _, info = env.step({"element": box, "kind": 1, "field": keys.index(key)})
            assert not terminated and not info.get("invalid"), key
        values = {e["id"]: e["value"] for e in obs["elements"] if e["id"] in boxes}
        assert values == {k: kept for k, (_, _, kept) in boxes.items()}
        _, reward, terminated, _, _ = env.step({"element": next(i for i, e in enumerate(obs["elements"]) if e["id"] == "go"),
                                                "kind": 0, "field": 0})
        assert (reward, terminated) == (1.0, True)
    finally:
        env.close()
