"""The CLI generated from the config dataclasses."""

from __future__ import annotations

import argparse
import dataclasses

import pytest

from trainers.run.config import (
    CurriculumConfig,
    DQNConfig,
    RewardConfig,
    add_config_arguments,
    config_from_args,
    config_from_dict,
    field_docs,
)

CONFIGS = (DQNConfig, RewardConfig, CurriculumConfig)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser()
    for cls in CONFIGS:
        add_config_arguments(p, cls)
    return p


@pytest.mark.parametrize("cls", CONFIGS)
def test_every_field_has_a_one_line_docstring(cls):
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):
        assert docs.get(f.name), f"{cls.__name__}.{f.name} has no docstring"
        assert "\n" not in docs[f.name]


def test_defaults_round_trip():
    args = parser().parse_args([])
    assert [config_from_args(cls, args) for cls in CONFIGS] == [cls() for cls in CONFIGS]


def test_options_reach_the_configs():
    args = parser().parse_args([
        "--learning-rate", "0.01", "--no-double-q", "--exploration", "epsilon", "--gamma", "0.9",
        "--augment-reward", "--reward-gamma", "0.5", "--curriculum", "warm-start", "--curriculum-decay-steps", "7",
    ])
    dqn, reward, cur = (config_from_args(cls, args) for cls in CONFIGS)
    assert (dqn.learning_rate, dqn.double_q, dqn.exploration, dqn.gamma) == (0.01, False, "epsilon", 0.9)
    assert reward == RewardConfig(augment=True, gamma=0.5)
    assert cur == CurriculumConfig(kind="warm-start", decay_steps=7)


def test_choices_are_enforced(capsys):
    with pytest.raises(SystemExit):
        parser().parse_args(["--curriculum", "sometimes"])
    assert "invalid choice" in capsys.readouterr().err


def test_help_carries_the_docstrings():
    text = parser().format_help()
    assert "Polyak coefficient of the target sync" in text
    assert "--augment-reward" in text and "--curriculum-initial-p" in text


def test_from_dict_refuses_unknown_fields():
    assert config_from_dict(DQNConfig, dataclasses.asdict(DQNConfig(seed=3))) == DQNConfig(seed=3)
    with pytest.raises(ValueError, match="no field"):
        config_from_dict(DQNConfig, {"learning_rate": 0.1, "lr_typo": 1})


@pytest.mark.parametrize("cls, kwargs", [
    (DQNConfig, {"train_freq": 0}), (DQNConfig, {"log_interval": 0}), (DQNConfig, {"target_update_interval": 0}),
    (DQNConfig, {"gamma": 5.0}), (DQNConfig, {"exploration_final_eps": 7.0}), (DQNConfig, {"seed": -5}),
    (DQNConfig, {"buffer_size": 10**12}), (DQNConfig, {"learning_rate": float("nan")}),
    (DQNConfig, {"max_grad_norm": float("inf")}), (DQNConfig, {"batch_size": 2.5}), (DQNConfig, {"num_envs": True}),
    (DQNConfig, {"n_steps": 3, "learning_starts": 2}), (RewardConfig, {"gamma": -0.1}),
    (CurriculumConfig, {"initial_p": 5.0}), (CurriculumConfig, {"decay_steps": -1}),
])
def test_the_python_api_refuses_what_the_cli_refuses(cls, kwargs):
    with pytest.raises(ValueError, match="must be") as info:
        cls(**kwargs)
    assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match="must be"):  # and so does a config read back from a checkpoint
        config_from_dict(cls, {**dataclasses.asdict(cls()), **kwargs})


@pytest.mark.parametrize("cls", CONFIGS)
def test_every_numeric_field_carries_its_range(cls):
    for f in dataclasses.fields(cls):
        if f.type in ("int", "float"):
            assert {"ge", "gt", "le"} & set(f.metadata), f"{cls.__name__}.{f.name} has no range"


def test_help_shows_the_ranges():
    text = " ".join(parser().format_help().split())
    assert "(default: 1; at least 1)" in text and "(default: 0.9; within [0, 1])" in text
