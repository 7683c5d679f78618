"""Every numeric option of every ``qweb`` command refuses a value out of range: one line, exit 2, nothing started.

``qweb`` runs in this process with no Chromium to be found (a launch would fail naming
``QWEB_CHROMIUM``) and an ``--out`` that must still not exist afterwards.
"""

from __future__ import annotations

import argparse

import pytest

from trainers.cli.main import build_parser
from trainers.run.spec import sets_from_flags

TRAIN = ("train", "--task", "click-test", "--steps", "10")
INET = ("train-inet", "--task", "click-test", "--steps", "10")
EVAL = ("eval", "--task", "click-test", "--episodes", "1")
RECORD = ("record", "--task", "click-test", "--policy", "oracle")
SHOW = ("show", "--task", "click-test", "--screenshot", "{out}/shot.png")
BENCH = ("bench", "--task", "click-test", "--seconds", "1")
EVAL_INET = ("eval-inet", "--task", "click-test", "--policy", "/no/such/inet.pt")
FILL = ("fill", "--form", "examples/forms/contact.html", "--field", "name=Ada", "--policy", "oracle")

DQN_BAD = (  # DQNConfig's options, on train and train-inet alike
    ("--learning-rate", "0"), ("--final-learning-rate", "-1"), ("--lr-decay-start", "-1"), ("--lr-decay-steps", "-1"),
    ("--buffer-size", "0"), ("--buffer-size", "10000000"), ("--learning-starts", "-1"), ("--batch-size", "0"),
    ("--gamma", "5"), ("--gamma", "nan"), ("--n-steps", "0"), ("--value-clip", "-1"), ("--train-freq", "0"),
    ("--gradient-steps", "0"), ("--target-update-interval", "0"), ("--tau", "0"), ("--max-grad-norm", "0"),
    ("--exploration-initial-eps", "1.5"), ("--exploration-final-eps", "7"), ("--exploration-fraction", "-1"),
    ("--exploration-steps", "-1"),
    ("--temperature", "0"), ("--eval-interval", "-1"), ("--eval-episodes", "0"), ("--checkpoint-interval", "-1"),
    ("--log-interval", "0"), ("--seed", "-1"), ("--seed", "1000"), ("--torch-threads", "0"), ("--num-envs", "0"),
    ("--stop-success", "1.5"), ("--stop-evals", "0"),
)
BAD = [  # (command, option, a value out of its range)
    *((TRAIN, flag, value) for flag, value in (*DQN_BAD,
        ("--steps", "-5"), ("--element-cap", "0"), ("--reward-gamma", "2"), ("--curriculum-initial-p", "5"),
        ("--curriculum-decay-steps", "-1"), ("--curriculum-final-p", "2"), ("--curriculum-mix-share", "1.5"),
        ("--curriculum-mix-start", "-1"), ("--vocab-size", "10000000000000"), ("--embedding-dim", "0"),
        ("--hidden-dim", "3"), ("--min-word-count", "0"), ("--max-fields", "0"), ("--attr-tokens", "1000"),
        ("--field-tokens", "0"), ("--shallow-context", "-1"), ("--num-actors", "0"), ("--envs-per-actor", "0"),
    )),
    *((INET, flag, value) for flag, value in (*DQN_BAD,
        ("--steps", "-5"), ("--pool", "0"), ("--eval-pool", "0"), ("--element-cap", "0"),
        ("--vocab-size", "10000000000000"), ("--embedding-dim", "0"), ("--hidden-dim", "3"), ("--attr-tokens", "0"),
        ("--key-tokens", "0"),
    )),
    (EVAL, "--episodes", "-1"), (EVAL, "--seed", "-5"), (EVAL, "--element-cap", "0"), (EVAL, "--warm-start-p", "5"),
    (EVAL, "--num-envs", "0"), (EVAL, "--num-envs", "65"),
    (RECORD, "--episodes", "0"), (RECORD, "--seed", "-1"), (RECORD, "--element-cap", "0"),
    (SHOW, "--seed", "-1"), (SHOW, "--oracle-steps", "-1"),
    (("demo", "--out", "{out}"), "--steps", "0"), (("demo", "--out", "{out}"), "--episodes", "-1"),
    (("demo", "--out", "{out}"), "--seed", "-1"),
    (BENCH, "--seconds", "-1"), (BENCH, "--seconds", "inf"), (BENCH, "--seed", "-1"), (BENCH, "--num-envs", "0"),
    (EVAL_INET, "--episodes", "0"), (EVAL_INET, "--seed", "-1"), (EVAL_INET, "--element-cap", "0"),
    (FILL, "--max-steps", "0"), (FILL, "--seed", "-1"), (FILL, "--element-cap", "0"),
]


@pytest.mark.parametrize("command, flag, value", BAD, ids=[f"{c[0]} {f} {v}" for c, f, v in BAD])
def test_a_value_out_of_range_is_refused_in_one_line_before_anything_starts(tmp_path, monkeypatch, capsys, command,
                                                                            flag, value):
    from trainers.cli.main import main

    monkeypatch.setenv("QWEB_CHROMIUM", "/no/such/chromium")
    out = tmp_path / "out"
    argv = [a.format(out=out) for a in command] + [flag, value]
    if (command[0] == "train" and flag not in ("--steps", "--seed", "--num-actors", "--envs-per-actor")) or (
            command[0] == "train-inet" and flag not in ("--steps", "--seed", "--pool", "--eval-pool", "--element-cap")):
        # qweb train and train-inet take hyper-parameters as config keys: the same value, as --set TABLE.KEY=VALUE
        rest, sets = sets_from_flags([flag, value])
        if command[0] == "train-inet" and (rest or sets[0].startswith("run.")):
            sets = [f"model.{flag[2:].replace('-', '_')}={value}"]  # an INETConfig field (key_tokens)
        else:
            assert not rest, flag
        argv = [*argv[:-2], "--set", sets[0]]
        flag = sets[0].split("=")[0].split(".")[1].replace("_", "-")
        flag = f"--{flag}"
    if command[0] in ("train", "train-inet", "record", "fill"):
        argv += ["--out", str(out)]
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "error:" in err, err
    assert flag in err or flag[2:].replace("-", "_") in err  # the option, or the model config's field
    assert "QWEB_CHROMIUM" not in err and "Traceback" not in err
    assert not out.exists()  # no folder made, nothing written


def numeric_options(parser: argparse.ArgumentParser) -> set[tuple[str, str]]:
    """(command, option) of every option taking a number, of every subcommand."""
    found = set()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        for action in p._actions:
            kind = getattr(action.type, "__name__", "")
            if action.option_strings and (action.type in (int, float) or kind in ("integer", "number")):
                found.add((name, action.option_strings[0]))
    return found


def test_every_numeric_option_of_every_command_is_tried_above():
    tried = {(command[0], flag) for command, flag, _ in BAD} | {("train", "--seed")}
    assert numeric_options(build_parser()) - tried == set()
