"""Ray runs (trainers.distributed) on a local instance: learning, a killed actor, the refusals.

One local Ray instance serves the module (``ray.init(num_cpus=2)``: this machine's cores); the
actors drive real headless Chromium on the bundled click-button page.
"""

from __future__ import annotations

import builtins
import json

import pytest

from trainers.cli.main import main
from trainers.distributed.config import RayConfig
from trainers.run.checkpoint import load_checkpoint
from trainers.run.spec import fresh_spec, resumed_spec

ray = pytest.importorskip("ray", reason="the qweb[ray] extra (scripts/setup.sh installs it)")

pytestmark = [pytest.mark.browser, pytest.mark.slow]


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def ray_trainer(out, steps, seed=0, sets=(), **ray_options):
    from trainers.distributed.trainer import RayTrainer

    spec = fresh_spec(preset="click-button/qweb", steps=steps, seed=seed, sets=tuple(sets))
    c = spec.configs
    return RayTrainer(spec.task, c["model"], c["dqn"], c["reward"], c["curriculum"], total_steps=spec.steps,
                      out_dir=out, progress=False, env_kwargs={"element_cap": spec.element_cap},
                      run_info=spec.run_info(), ray_config=RayConfig(**{"num_actors": 2, **ray_options}))


# The recipe this test learns with, pinned here: the preset's own schedule moves with its versions
# (version 3 runs at book-flight's pace: an update every 4 steps, its stop counted only from 6k).
# Constant 1e-3, an update every step, 50-episode evaluations every 500 steps, stopping at two 100%s
# (with 20-episode evaluations a policy near 90% could pass two of them: best.pt read 86% on the test block).
PINNED_RECIPE = ("dqn.train_freq=1", "dqn.num_envs=1", "dqn.eval_interval=500", "dqn.eval_episodes=50",
                 "dqn.stop_start=0", "dqn.final_learning_rate=0", "dqn.lr_decay_start=0", "dqn.lr_decay_steps=0")


def test_two_actors_learn_click_button(local_ray, tmp_path, capsys):
    # Stops once two validation evaluations in a row are at 100%; 6000 steps is the cap.
    trainer = ray_trainer(tmp_path / "run", steps=6000, sets=PINNED_RECIPE)
    result = trainer.run()
    assert trainer.best_score is not None and trainer.best_score[0] >= 0.9, trainer.best_score
    # best.pt is an ordinary run checkpoint: `qweb eval` scores it on 50 test-block episodes.
    capsys.readouterr()
    assert main(["eval", "--policy", str(tmp_path / "run" / "best.pt"), "--task", "click-button", "--episodes", "50",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["success_rate"] >= 0.9
    assert result.global_step <= 6000 and result.episodes > 0


def test_a_killed_actor_is_restarted_and_the_counters_hold(local_ray, tmp_path):
    trainer = ray_trainer(tmp_path / "run", steps=800, sets=("dqn.eval_interval=0", "dqn.checkpoint_interval=400"))
    store, killed = trainer.store, []

    def store_then_kill(batch):
        out = store(batch)
        if not killed and trainer.global_step >= 300:
            ray.kill(trainer.actors[0], no_restart=False)  # its process dies; Ray restarts it
            killed.append(trainer.global_step)
        return out

    trainer.store = store_then_kill
    result = trainer.run()
    assert killed and trainer.restarts >= 1
    assert result.global_step == 800  # the lost batch is collected again, never counted twice
    ckpt = load_checkpoint(tmp_path / "run" / "checkpoint.pt")
    assert ckpt.counters["global_step"] == 800 and ckpt.counters["episodes"] == result.episodes
    assert ckpt.extra["ray"]["restarts"] == trainer.restarts
    # Both actors kept collecting after the kill: each took episodes past the ones before it.
    assert all(slot > 0 for slot in ckpt.extra["ray"]["next_slot"])
    assert ckpt.extra["replay_len"] > 0 and ckpt.counters["updates"] > 0


def test_resume_starts_past_every_used_episode_index(local_ray, tmp_path):
    from trainers.distributed.trainer import RayTrainer

    ray_trainer(tmp_path / "run", steps=200, sets=("dqn.eval_interval=0",)).run()
    ckpt = load_checkpoint(tmp_path / "run" / "checkpoint.pt")
    saved, spec = ckpt.extra["ray"], resumed_spec(ckpt, steps=300)
    c = spec.configs
    again = RayTrainer(spec.task, c["model"], c["dqn"], c["reward"], c["curriculum"], total_steps=spec.steps,
                       out_dir=tmp_path / "run", resume=True, progress=False, run_info=spec.run_info(),
                       env_kwargs={"element_cap": spec.element_cap}, ray_config=RayConfig(num_actors=1))
    used = [RayConfig(num_actors=2).episode_index(saved["base"], a, s - 1) for a, s in enumerate(saved["next_slot"])]
    assert again.base == max(used) + 1 and again.global_step == 200 and len(again.core.rb) == ckpt.extra["replay_len"]
    assert again.run().global_step == 300


def test_curriculum_and_meta_refuse_ray_in_one_line(tmp_path, capsys):
    assert main(["train", "--task", "click-button", "--set", "curriculum.kind=warm-start", "--ray",
                 "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "warm-start curriculum" in err and "--ray" in err
    assert not (tmp_path / "a").exists()  # refused before the folder is touched
    (tmp_path / "inet.pt").write_bytes(b"")
    assert main(["train", "--task", "click-button", "--trainer", "meta", "--inet", str(tmp_path / "inet.pt"), "--ray",
                 "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "MetaQWeb" in err and not (tmp_path / "b").exists()


def test_ray_missing_is_a_one_line_error_naming_the_extra(tmp_path, capsys, monkeypatch):
    real_import = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray" or name.startswith("ray."):
            raise ImportError("No module named 'ray'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    monkeypatch.setattr("importlib.import_module", lambda name, *a: no_ray(name))
    assert main(["train", "--preset", "click-button/qweb", "--ray", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "pip install 'qweb[ray]'" in err
