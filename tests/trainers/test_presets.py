"""Presets: every shipped one resolves to valid configs; bad names, keys and values are refused in one line."""

from __future__ import annotations

import pytest

from trainers import presets
from trainers.presets import PresetError, build_configs, list_presets, load_preset, parse_override

SHIPPED = list_presets()


def test_the_headline_rows_have_presets():
    for name in ("book-flight-form/se-ar", "social-media-all/se-ar", "login-user/ar", "click-pie/se", "enter-password/demo"):
        assert name in SHIPPED
    assert not any(n.rsplit("/", 1)[-1].startswith("_") for n in SHIPPED)  # shared settings are not runs


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_preset_resolves_to_configs(name):
    from browser_env.tasks import get_task

    p = load_preset(name)
    get_task(p.task)  # a task that exists
    configs = build_configs(p)
    assert configs["dqn"].exploration_steps > 0  # absolute schedules only
    if p.init_preset():
        assert p.init_preset() in SHIPPED


def test_extends_merges_key_by_key_and_the_file_keeps_its_own_description():
    p = load_preset("book-flight-form/se-ar")
    cfg = build_configs(p)
    assert cfg["model"].min_word_count == 3 and cfg["model"].shallow  # from _learner, and its own
    assert cfg["dqn"].n_steps == 3 and cfg["dqn"].lr_decay_start == 15000
    assert cfg["reward"].augment
    assert "book-flight-form" in p.description


def test_extends_a_list_merges_left_to_right_then_the_file(tmp_path, monkeypatch):
    monkeypatch.setattr(presets, "PRESET_ROOT", tmp_path)
    (tmp_path / "_a.toml").write_text("[dqn]\nn_steps = 3\nbatch_size = 16\n")
    (tmp_path / "_b.toml").write_text("[dqn]\nbatch_size = 64\ntrain_freq = 4\n")
    (tmp_path / "x.toml").write_text('extends = ["_a", "_b"]\n[run]\ntask = "click-button"\nsteps = 10\n'
                                     "[dqn]\nexploration_steps = 5\ntrain_freq = 2\n")
    dqn = build_configs(load_preset("x"))["dqn"]
    assert (dqn.n_steps, dqn.batch_size, dqn.train_freq) == (3, 64, 2)
    (tmp_path / "y.toml").write_text('extends = ["_a", 7]\n')
    with pytest.raises(PresetError, match="extends must be a preset name or a list of them"):
        load_preset("y")


def test_set_overrides_one_key_with_toml_values():
    p = load_preset("login-user/ar", ["dqn.batch_size=64", "model.shallow=true", "dqn.learning_rate=5e-4", "run.steps=100"])
    cfg = build_configs(p)
    assert (cfg["dqn"].batch_size, cfg["model"].shallow, cfg["dqn"].learning_rate, p.run["steps"]) == (64, True, 5e-4, 100)
    assert parse_override("curriculum.kind=goal-sim") == ("curriculum", "kind", "goal-sim")  # a bare word is a string


@pytest.mark.parametrize(("name", "sets", "message"), [
    ("no-such/preset", [], "no preset 'no-such/preset'"),
    ("../secrets", [], "preset name"),
    ("login-user/ar", ["dqn.batchsize=64"], "dqn.batchsize is not a field of DQNConfig"),
    ("login-user/ar", ["optim.lr=1"], "no table 'optim'"),
    ("login-user/ar", ["dqn.batch_size"], "expected TABLE.KEY=VALUE"),
    ("login-user/ar", ["run.steps=0"], "run.steps must be at least 1"),
    ("login-user/ar", ["run.steps=many"], "run.steps must be int"),
    ("login-user/ar", ["run.color=red"], "run.color is not a run key"),
    ("login-user/ar", ["dqn.exploration_steps=0"], "dqn.exploration_steps"),
    ("login-user/ar", ["curriculum.kind=sideways"], "[curriculum]"),
])
def test_bad_presets_and_overrides_are_refused_in_one_line(name, sets, message):
    with pytest.raises(PresetError) as exc:
        load_preset(name, sets)
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_a_step_size_decay_must_have_an_absolute_length(tmp_path, monkeypatch):
    monkeypatch.setattr(presets, "PRESET_ROOT", tmp_path)
    (tmp_path / "x.toml").write_text('[run]\ntask = "click-button"\nsteps = 10\n[dqn]\nexploration_steps = 5\n'
                                     'final_learning_rate = 1e-4\nlr_decay_start = 5\n')
    with pytest.raises(PresetError, match="lr_decay_steps"):
        load_preset("x")
    (tmp_path / "loop.toml").write_text('extends = "loop"\n')
    with pytest.raises(PresetError, match="cycle"):
        load_preset("loop")
    (tmp_path / "bad.toml").write_text("[run\n")
    with pytest.raises(PresetError, match="not valid TOML"):
        load_preset("bad")


def test_config_show_prints_resolvable_toml():
    import tomllib

    p = load_preset("social-media-all/se-ar-staged")
    text = p.to_toml()
    data = tomllib.loads(text)
    assert data["run"]["init_from"] == "preset:social-media-all/se-ar-base"
    assert data["model"]["shallow_context"] == 16 and data["dqn"]["learning_rate"] == 1e-4
