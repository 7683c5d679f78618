"""Named, versioned presets: one TOML file per results row, so a row is one command.

A preset lives at ``trainers/presets/<name>.toml`` (``book-flight-form/se-ar`` is
``trainers/presets/book-flight-form/se-ar.toml``), like rl-baselines3-zoo's
``hyperparams/dqn.yml``. Its tables are the run's configs by the names a checkpoint stores
them under, plus ``[run]``::

    extends = "base"                 # another preset, resolved first (tables merge key by key);
                                     # or a list of them, merged left to right
    version = 1                      # bump when a change alters what the preset trains
    description = "QWeb+SE+AR on book-flight-form"
    reproduces = "results/bookflight.md, 99.5% (1 seed)"
    paper = "100"                    # the paper's figure for the same row

    [run]                            # task, steps, trainer, element_cap, init_from, inet
    task = "book-flight-form"
    steps = 115000

    [model]                          # agent.QWebConfig fields
    shallow = true
    [dqn]                            # trainers.run.config.DQNConfig fields
    exploration_steps = 57500        # schedules are in absolute env steps
    [reward]                         # RewardConfig
    [curriculum]                     # CurriculumConfig

Every schedule inside a preset is in absolute env steps (``dqn.exploration_steps``,
``dqn.lr_decay_steps``, ``curriculum.decay_steps``), so what a run trains never depends on
where it was stopped: stopping and ``--resume`` equals the uninterrupted run. A preset's
``run.init_from`` may name another preset (``"preset:NAME"``): the run trains that one
first, in a folder of its own, and starts from its weights (a continuation is a field, not a
second command).

``--set dqn.batch_size=64`` overrides one key; values are TOML (``true``, ``1e-4``, ``"x"``),
a bare word is a string.
"""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

PRESET_ROOT = Path(str(resources.files(__name__)))
RUN_KEYS = {
    "task": str, "steps": int, "trainer": str, "element_cap": int, "init_from": str, "inet": str, "label_names": str,
}
"""Keys of ``[run]`` and their types."""
META_KEYS = ("extends", "version", "description", "reproduces", "paper")
CONFIG_TABLES = ("model", "dqn", "reward", "curriculum")
INIT_PRESET = "preset:"
_MAX_EXTENDS = 8


class PresetError(ValueError):
    """A preset that does not exist or does not describe a run (one line, naming the key)."""


@dataclass(frozen=True)
class Preset:
    """A resolved preset: everything one ``qweb train`` needs."""

    name: str
    """Name the preset was loaded by (``book-flight-form/se-ar``)."""
    version: int
    """The file's version; saved in the checkpoint with the name."""
    description: str
    """One line: what the preset trains."""
    reproduces: str
    """The results row it reproduces, or an empty string."""
    run: dict[str, Any]
    """The ``[run]`` table: task, steps, trainer, element_cap, init_from, inet."""
    configs: dict[str, dict[str, Any]] = field(default_factory=dict)
    """``model``/``dqn``/``reward``/``curriculum`` field values (only those the preset sets)."""
    paper: str = ""
    """The paper's figure for the same row (``shared/paper/RESULTS.md``), shown beside ours; or empty."""

    @property
    def task(self) -> str:
        """The task the preset trains on."""
        return self.run["task"]

    def init_preset(self) -> str | None:
        """The preset whose weights this one starts from, if ``run.init_from`` names one."""
        init = self.run.get("init_from")
        return init[len(INIT_PRESET):] if isinstance(init, str) and init.startswith(INIT_PRESET) else None

    def to_toml(self) -> str:
        """The resolved preset as TOML (``qweb config show``); defaults not set stay out."""
        lines = [f'# preset {self.name} v{self.version}: {self.description}']
        if self.reproduces:
            lines.append(f"# reproduces: {self.reproduces}")
        for table, values in (("run", self.run), *((t, self.configs.get(t, {})) for t in CONFIG_TABLES)):
            lines += ["", f"[{table}]"] + [f"{k} = {_toml_value(v)}" for k, v in values.items()]
        return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(value)


def preset_path(name: str) -> Path:
    """The file of preset ``name``; refuses names that leave the preset folder."""
    parts = name.split("/")
    if not name or any(p in ("", ".", "..") or not all(c.isalnum() or c in "-_." for c in p) for p in parts):
        raise PresetError(f"preset name {name!r}: use letters, digits, '-', '_' and '/' (see `qweb presets`)")
    return PRESET_ROOT.joinpath(*parts).with_suffix(".toml")


def list_presets() -> list[str]:
    """Names of every shipped preset that is a run, sorted (``_name`` files only hold shared settings)."""
    names = (p.relative_to(PRESET_ROOT).with_suffix("").as_posix() for p in PRESET_ROOT.rglob("*.toml"))
    return sorted(n for n in names if not n.rsplit("/", 1)[-1].startswith("_"))


def _read(name: str) -> dict[str, Any]:
    path = preset_path(name)
    if not path.is_file():
        raise PresetError(f"no preset {name!r}; `qweb presets` lists them")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise PresetError(f"preset {name} ({path}): not valid TOML: {exc}") from exc


def _merge(base: dict[str, Any], top: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in top.items():
        out[key] = _merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def _raw(name: str, depth: int = 0) -> dict[str, Any]:
    if depth > _MAX_EXTENDS:
        raise PresetError(f"preset {name}: `extends` chain longer than {_MAX_EXTENDS} (a cycle?)")
    data = _read(name)
    parent = data.get("extends")
    if parent is None:
        return data
    parents = [parent] if isinstance(parent, str) else parent
    if not isinstance(parents, list) or not parents or not all(isinstance(p, str) for p in parents):
        raise PresetError(f"preset {name}: extends must be a preset name or a list of them")
    base: dict[str, Any] = {}
    for each in parents:  # left to right: a later parent's keys win, the file's own over all
        base = _merge(base, _raw(each, depth + 1))
    merged = _merge(base, data)
    merged["extends"] = parent
    for key in ("version", "description", "reproduces", "paper"):  # these describe the file itself, never inherited
        if key not in data:
            merged.pop(key, None)
    return merged


def preset_header(name: str) -> tuple[int, str] | None:
    """A preset's version and paper figure, read without checking its tables; None when no such preset.

    A results table reads the presets as they are now; one edited with a key the running code lacks,
    or renamed, must not stop the table from being written.
    """
    try:
        data = _raw(name)
    except PresetError:
        return None
    version = data.get("version", 1)
    return (version if isinstance(version, int) else 1), str(data.get("paper", ""))


def parse_override(text: str) -> tuple[str, str, Any]:
    """``table.key=value`` (``--set``) as ``(table, key, value)``; the value is read as TOML."""
    lhs, sep, rhs = text.partition("=")
    table, dot, key = lhs.strip().partition(".")
    if not sep or not dot or not key:
        raise PresetError(f"--set {text!r}: expected TABLE.KEY=VALUE, e.g. dqn.batch_size=64")
    try:
        value = tomllib.loads(f"v = {rhs.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs.strip()  # a bare word: a string
    return table, key, value


def _config_classes() -> dict[str, type]:
    from agent import QWebConfig
    from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig

    return {"model": QWebConfig, "dqn": DQNConfig, "reward": RewardConfig, "curriculum": CurriculumConfig}


def _check_tables(name: str, data: dict[str, Any]) -> None:
    unknown = sorted(set(data) - set(META_KEYS) - {"run", *CONFIG_TABLES})
    if unknown:
        raise PresetError(f"preset {name}: unknown key(s) {', '.join(unknown)} (tables: run, {', '.join(CONFIG_TABLES)})")
    run = data.get("run", {})
    for key, value in run.items():
        if key not in RUN_KEYS:
            raise PresetError(f"preset {name}: run.{key} is not a run key ({', '.join(RUN_KEYS)})")
        if not isinstance(value, RUN_KEYS[key]) or isinstance(value, bool):
            raise PresetError(f"preset {name}: run.{key} must be {RUN_KEYS[key].__name__}, not {value!r}")
    for key in ("task", "steps"):
        if key not in run:
            raise PresetError(f"preset {name}: run.{key} is required")
    if run["steps"] < 1:
        raise PresetError(f"preset {name}: run.steps must be at least 1, not {run['steps']}")
    classes = _config_classes()
    for table in CONFIG_TABLES:
        values = data.get(table, {})
        if not isinstance(values, dict):
            raise PresetError(f"preset {name}: [{table}] must be a table")
        names = {f.name for f in dataclasses.fields(classes[table])}
        for key in values:
            if key not in names:
                raise PresetError(f"preset {name}: {table}.{key} is not a field of {classes[table].__name__}")


def _check_schedules(name: str, dqn: dict[str, Any]) -> None:
    """Schedules in absolute steps only, so the run does not depend on where it is stopped."""
    if dqn.get("exploration", "epsilon") == "epsilon" and not dqn.get("exploration_steps"):
        raise PresetError(f"preset {name}: set dqn.exploration_steps (absolute env steps), not a fraction of the run")
    if dqn.get("final_learning_rate") and not dqn.get("lr_decay_steps"):
        raise PresetError(f"preset {name}: a step-size decay needs dqn.lr_decay_steps (absolute env steps)")


def load_preset(name: str, overrides: list[str] | tuple[str, ...] = ()) -> Preset:
    """Read, resolve (``extends``) and check preset ``name``, with ``--set`` overrides applied.

    Raises:
        PresetError: a missing preset, bad TOML, an unknown table or key, a value the config
            refuses, or a schedule that depends on the run's length.
    """
    data = _raw(name)
    for text in overrides:
        table, key, value = parse_override(text)
        if table not in ("run", *CONFIG_TABLES):
            raise PresetError(f"--set {text}: no table {table!r} (run, {', '.join(CONFIG_TABLES)})")
        data.setdefault(table, {})[key] = value
    _check_tables(name, data)
    _check_schedules(name, data.get("dqn", {}))
    classes = _config_classes()
    for table in CONFIG_TABLES:
        try:
            classes[table](**data.get(table, {}))
        except (TypeError, ValueError) as exc:
            raise PresetError(f"preset {name}: [{table}] {exc}") from exc
    version = data.get("version", 1)
    if not isinstance(version, int):
        raise PresetError(f"preset {name}: version must be an integer")
    return Preset(
        name=name, version=version, description=str(data.get("description", "")),
        reproduces=str(data.get("reproduces", "")), run={"trainer": "dqn", "element_cap": 100, **data["run"]},
        configs={t: dict(data.get(t, {})) for t in CONFIG_TABLES}, paper=str(data.get("paper", "")),
    )


def build_configs(preset: Preset) -> dict[str, Any]:
    """The four config objects of a preset, by checkpoint name."""
    return {table: cls(**preset.configs.get(table, {})) for table, cls in _config_classes().items()}
