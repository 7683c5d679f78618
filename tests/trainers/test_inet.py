"""INET (MetaQWeb's instructor): the instruction env's rewards, the network, and that training works."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from agent import Vocabulary, collate
from agent.encoding import ATTRIBUTES
from agent.inet import INET, INETConfig, encode_instruction_state, inet_actions, inet_composite_q, max_inet_q
from tests.trainers.conftest import element
from trainers.meta.inet_trainer import INETTrainer, Instructor, evaluate_instructions, load_inet
from trainers.meta.instruction_env import InstructionEnv, InstructionSample, save_pool, value_correct
from trainers.run.config import DQNConfig

VALUE, TEXT, ID = (ATTRIBUTES.index(a) for a in ("value", "text", "id"))
WORDS = ("apple", "river", "stone", "maple", "cloud", "amber", "delta", "ember", "frost", "grove")
KEYS = ("first", "last", "city")


def flight_sample() -> InstructionSample:
    els = [element(0, "div", parent=-1, id="area"), element(1, "label", text="From"),
           element(2, "input", type="text", id="flight-from", value="San Francisco, CA (SFO)", placeholder="City"),
           element(3, "input", type="text", id="datepicker", value="01/05/2026")]
    return InstructionSample("book-flight-form", 0, els, [("from", "SFO"), ("date", "1/5/2026")],
                             {"from": ["San Francisco, CA (SFO)"], "date": ["01/05/2026"]})


def form_sample(seed: int) -> InstructionSample:
    """A form whose boxes come in random order: where a key's value is must be read, not remembered."""
    rng = np.random.default_rng(seed)
    els, fields = [element(0, "div", parent=-1, id="area")], []
    for key in rng.permutation(KEYS):
        value = str(rng.choice(WORDS))
        box = len(els)
        els.append(element(box, "div", parent=0, **{"class": "row"}))
        els.append(element(box + 1, "label", parent=box, text=str(key).title()))
        els.append(element(box + 2, "input", parent=box, type="text", id=f"{key}-box", value=value))
        fields.append((str(key), value))
    els.append(element(len(els), "button", text="Submit"))
    return InstructionSample("form", seed, els, sorted(fields))


def test_value_correct_normalises_and_accepts_the_goal_value():
    assert value_correct("01/05/2026", ["1/5/2026"])
    assert value_correct("San Francisco, CA (SFO)", ["SFO", "San Francisco, CA (SFO)"])
    assert not value_correct("San Francisco", ["SFO", "San Francisco, CA (SFO)"])
    assert not value_correct("", [""])


def test_instruction_env_rewards_right_and_wrong_values():
    env = InstructionEnv([flight_sample()])
    obs, info = env.reset(seed=0)
    keys = [info["key"]]
    keys.append(env.reset()[1]["key"])
    assert sorted(keys) == ["date", "from"]  # every key once, without replacement
    env.reset(seed=0)
    while env._current[1] != "from":
        env.reset()
    _, r, terminated, _, info = env.step({"element": 2, "attribute": VALUE})
    assert (r, terminated, info["cause"]) == (1.0, True, None)
    env.reset(seed=0)
    while env._current[1] != "from":
        env.reset()
    _, r, _, _, info = env.step({"element": 2, "attribute": ID})
    assert (r, info["cause"]) == (-1.0, "wrong attribute")
    env.reset(seed=0)
    while env._current[1] != "from":
        env.reset()
    _, r, _, _, info = env.step({"element": 3, "attribute": VALUE})
    assert (r, info["cause"]) == (-1.0, "wrong element")
    with pytest.raises(RuntimeError):
        env.step({"element": 2, "attribute": VALUE})


def test_inet_shapes_and_composite_q():
    torch.manual_seed(0)
    config = INETConfig(hidden_dim=16, embedding_dim=8)
    vocab = Vocabulary()
    samples = [flight_sample(), form_sample(1)]
    encs = [encode_instruction_state(s.elements, k, vocab, config) for s in samples for k, _ in s.fields[:2]]
    batch = collate(encs)
    q = INET(config)(batch)
    b, n = len(encs), max(len(s.elements) for s in samples)
    assert q.q_element.shape == (b, n) and q.q_attribute.shape == (b, len(ATTRIBUTES))
    assert q.attribute_mask.shape == (b, n, len(ATTRIBUTES))
    comp = q.composite()
    assert torch.allclose(comp[1, 2, VALUE], q.q_element[1, 2] + q.q_attribute[1, VALUE])
    actions = inet_actions(q)  # (B, 2)
    assert torch.allclose(inet_composite_q(q, actions), max_inet_q(q))
    assert q.attribute_mask[torch.arange(b), actions[:, 0], actions[:, 1]].all()  # never an empty attribute
    explored = inet_actions(q, epsilon=1.0, generator=torch.Generator().manual_seed(0))
    assert q.attribute_mask[torch.arange(b), explored[:, 0], explored[:, 1]].all()
    assert not q.attribute_mask[0, 0, VALUE] and q.attribute_mask[0, 2, VALUE]  # empty attributes are never copied


def test_short_training_beats_random_on_a_small_pool(tmp_path):
    pool, held_out = [form_sample(s) for s in range(40)], [form_sample(1000 + s) for s in range(30)]
    save_pool(tmp_path / "pool.json", pool)
    save_pool(tmp_path / "eval_pool.json", held_out)
    config = INETConfig(hidden_dim=32, embedding_dim=16)
    dqn = DQNConfig(learning_starts=30, batch_size=16, eval_interval=0, checkpoint_interval=0, exploration_fraction=0.5, seed=0)
    trainer = INETTrainer("form", config, dqn, total_steps=400, out_dir=tmp_path, pool=40, eval_pool=30, progress=False)
    untrained = evaluate_instructions(Instructor(INET(config).eval(), trainer.vocab, config, list(KEYS)), held_out)
    result = trainer.run()
    assert result["fully_right_rate"] >= untrained["fully_right_rate"] + 0.5, (result, untrained)
    assert result["fully_right_rate"] >= 0.8, result
    loaded = load_inet(tmp_path / "checkpoint.pt")  # the checkpoint writes the same instructions
    again = evaluate_instructions(loaded.instructor, held_out)
    assert again["fully_right_rate"] == result["fully_right_rate"]
    assert set(again) >= {"errors", "field_accuracy", "unsolvable"}
