"""The config dataclasses: documented fields, ranges, and the keys ``qweb config show`` explains."""

from __future__ import annotations

import dataclasses

import pytest

from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig, config_from_dict, describe_field, field_docs

CONFIGS = (DQNConfig, RewardConfig, CurriculumConfig)


@pytest.mark.parametrize("cls", CONFIGS)
def test_every_field_has_a_one_line_docstring(cls):
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):
        assert docs.get(f.name), f"{cls.__name__}.{f.name} has no docstring"
        assert "\n" not in docs[f.name]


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


def test_config_show_explains_every_key_with_its_range(capsys):
    """``qweb config show`` prints each key with its docstring and range, and what --set changed."""
    from trainers.cli.main import main

    assert main(["config", "show", "login-user/ar", "--set", "dqn.tau=0.5"]) == 0
    out = capsys.readouterr().out
    tau = next(line for line in out.splitlines() if line.startswith("tau = "))
    assert tau.startswith("tau = 0.5") and "Polyak coefficient of the target sync" in tau and "(within (0, 1])" in tau
    for cls, table in ((DQNConfig, "dqn"), (RewardConfig, "reward"), (CurriculumConfig, "curriculum")):
        section = out.split(f"[{table}]")[1].split("\n[")[0]
        for f in dataclasses.fields(cls):
            line = next(x for x in section.splitlines() if x.startswith(f"{f.name} = "))
            assert f"# {describe_field(cls, f.name)}" in line
