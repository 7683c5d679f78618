"""Fixtures of the trainer tests: hand-made observations and a browser-free fake task env.

``qweb/fake-form-v0`` follows docs/observation.md closely enough for the training loop
(observations, rewards, ``info`` keys, warm start, goal subsets) without a browser, so
the loop, resume and checkpoints can be tested in seconds. The real-browser tests use
the bundled tasks.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.envs.registration import register, registry

from browser_env.spaces import action_space, observation_space

WORDS = ("apple", "river", "stone", "maple", "cloud")
LABELS = ("Submit", "Cancel", "Reset")


def element(ref: int, tag: str, parent: int = 0, text: str = "", **attrs: Any) -> dict[str, Any]:
    el = {
        "ref": ref, "parent": parent, "depth": 0 if parent < 0 else 1, "tag": tag, "text": text,
        "value": "", "id": "", "class": "", "name": "", "type": "", "placeholder": "",
        "checked": 0, "selected": 0, "focused": 0, "visible": 1, "leaf": int(parent >= 0), "acted": 0,
        "bbox": np.array([10.0, 20.0 * ref, 60.0, 18.0], dtype=np.float32),
    }
    el.update(attrs)
    return el


class FakeFormEnv(gymnasium.Env):
    """Type the word into the box and press Submit (like enter-text); Cancel fails."""

    metadata = {"render_modes": []}

    def __init__(self, max_steps: int = 5) -> None:
        self.max_steps = max_steps
        self.task = SimpleNamespace(name="fake-form")
        # The real spaces (not checked: env checker off), so that gymnasium.make_vec can batch it.
        self.observation_space = observation_space(10)
        self.action_space = action_space(10, 1)

    def _obs(self) -> dict:
        els = [element(0, "div", parent=-1, id="area")]
        els.append(element(1, "input", type="text", id="tt", value=self.value))
        els += [element(2 + i, "button", text=label) for i, label in enumerate(self.order)]
        return {"utterance": f'Enter "{self.word}" and press Submit.',
                "fields": ({"key": "text", "value": self.word},), "elements": tuple(els)}

    def _info(self, success: bool = False, invalid: str | None = None) -> dict:
        return {"success": success, "potential": float(self.value == self.word),
                "satisfied": [self.value == self.word], "invalid_action": invalid, "steps": self.steps}

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        options = dict(options or {})
        rng = np.random.default_rng(seed)
        self.word = str(rng.choice(WORDS))
        self.order = list(rng.permutation(LABELS))
        self.value, self.steps = "", 0
        if rng.random() < float(options.pop("warm_start_p", 0.0)):
            self.value = self.word
        options.pop("goal_subset", None)
        options.pop("goal_subset_end", None)
        options.pop("goal_subset_instruction", None)  # one field: nothing to narrow
        assert not options, options
        self.elements = self._obs()["elements"]
        info = self._info()
        info.update(goal=[{"selector": "#tt", "check": "value", "equals": self.word, "terminal": False}],
                    instruction=[["text", self.word]], seed=seed)
        return self._obs(), info

    def step(self, action: dict) -> tuple[dict, float, bool, bool, dict]:
        self.steps += 1
        e, kind, field = int(action["element"]), int(action["kind"]), int(action.get("field", 0))
        el = self.elements[e] if 0 <= e < len(self.elements) else None
        terminated, success, invalid = False, False, None
        if el is None:
            invalid = "index"
        elif kind == 1:
            if el["tag"] == "input" and field == 0:
                self.value = self.word
            else:
                invalid = "takes no text"
        elif el["tag"] == "button":
            terminated = el["text"] in ("Submit", "Cancel")
            success = el["text"] == "Submit" and self.value == self.word
        # The step limit ends the task as a failure: terminated, as the real env reports it.
        step_limit = not terminated and self.steps >= self.max_steps
        reward = (1.0 if success else -1.0) if terminated or step_limit else -0.1
        obs = self._obs()
        self.elements = obs["elements"]
        info = self._info(success and terminated, invalid)
        if step_limit:
            info["step_limit"] = True
        return obs, reward, terminated or step_limit, False, info


if "qweb/fake-form-v0" not in registry:
    register(id="qweb/fake-form-v0", entry_point=FakeFormEnv, disable_env_checker=True)


@pytest.fixture
def fake_obs():
    """A fake-form observation for a given seed."""
    def make(seed: int = 0) -> dict:
        env = FakeFormEnv()
        return env.reset(seed=seed)[0]

    return make


def flip_bit_in_tensor_data(path, member_part: str = "/data/") -> str:
    """Flip one bit in the middle of the largest tensor stored in the torch zip ``path``.

    Returns the name of the zip member changed. The byte offset is found from the member's
    local header (30 bytes, then its name and extra field), so only tensor bytes change.
    """
    import struct
    import zipfile
    from pathlib import Path

    with zipfile.ZipFile(path) as archive:
        info = max((i for i in archive.infolist() if member_part in i.filename), key=lambda i: i.file_size)
    data = bytearray(Path(path).read_bytes())
    name_len, extra_len = struct.unpack_from("<HH", data, info.header_offset + 26)
    start = info.header_offset + 30 + name_len + extra_len
    data[start + info.file_size // 2] ^= 0x10
    Path(path).write_bytes(bytes(data))
    return info.filename


@pytest.fixture
def flip_tensor_bit():
    """``flip_bit_in_tensor_data`` as a fixture."""
    return flip_bit_in_tensor_data
