"""What one ``qweb train`` runs: a preset resolved with its overrides, or a run resumed from its checkpoint.

A new run comes from a preset (``trainers.presets``) or from ``--task`` alone (the configs'
defaults), with ``--seed`` and ``--set TABLE.KEY=VALUE`` on top; its schedules are then made
absolute (``schedules.resolve_schedules``) and the whole spec is saved in every checkpoint.
``--resume`` reads that spec back (nanoGPT's habit): nothing needs retyping, a larger
``--steps`` is the only change it takes, and any other option that differs from the
checkpoint is refused by name.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from agent import QWebConfig
from browser_env.elements import LABEL_NAMES
from trainers.dqn.schedules import legacy_dqn_config, resolve_schedules
from trainers.presets import CONFIG_TABLES, INIT_PRESET, RUN_KEYS, Preset, PresetError, load_preset, parse_override
from trainers.run.checkpoint import Checkpoint, CheckpointError
from trainers.run.config import CurriculumConfig, DQNConfig, RewardConfig, config_from_dict

DEFAULT_STEPS = 10_000
CONFIG_CLASSES: dict[str, type] = {"model": QWebConfig, "dqn": DQNConfig, "reward": RewardConfig,
                                   "curriculum": CurriculumConfig}
"""The run's config dataclasses, by the table (and checkpoint) name of each."""


@dataclass(frozen=True)
class TrainSpec:
    """Everything a training run is: what it trains, for how long, with which configs."""

    task: str
    """Task name (``qweb/<task>-v0``)."""
    steps: int
    """Env steps the run trains to."""
    configs: dict[str, Any]
    """``model``/``dqn``/``reward``/``curriculum`` config objects, schedules absolute."""
    trainer: str = "dqn"
    """``dqn``, or ``meta`` (MetaQWeb with a frozen INET)."""
    inet: str | None = None
    """The INET checkpoint of ``trainer = "meta"``."""
    element_cap: int = 100
    """Most DOM elements observed."""
    label_names: str | None = None
    """How form controls' names are read (``browser_env.env.LABEL_NAMES``); None: the task's."""
    init_from: str | None = None
    """A checkpoint whose weights the run starts from, or ``preset:NAME`` (that preset's run, trained first)."""
    preset: str | None = None
    """The preset's name, None for ``--task`` alone."""
    preset_version: int | None = None
    """The preset file's version when the run started."""
    sets: tuple[str, ...] = ()
    """The ``--set`` overrides the run started with."""

    def run_info(self) -> dict[str, Any]:
        """The spec's plain part, saved in every checkpoint (``extra["run"]``)."""
        return {"task": self.task, "steps": self.steps, "trainer": self.trainer, "inet": self.inet,
                "init_from": self.init_from, "preset": self.preset, "preset_version": self.preset_version,
                "sets": list(self.sets), **self.env_kwargs()}

    def env_kwargs(self) -> dict[str, Any]:
        """The env arguments the run's pages are made with: its element cap and label names."""
        return {"element_cap": self.element_cap,
                **({"label_names": self.label_names} if self.label_names is not None else {})}

    def init_preset(self) -> str | None:
        """The preset whose run this one starts from, when ``init_from`` names one."""
        return self.init_from[len(INIT_PRESET):] if self.init_from and self.init_from.startswith(INIT_PRESET) else None


def _apply_sets(preset: Preset, sets: tuple[str, ...]) -> dict[str, dict[str, Any]]:
    """The preset's config values with ``--set`` overrides, each checked against its dataclass."""
    values = {t: dict(preset.configs.get(t, {})) for t in CONFIG_TABLES}
    for text in sets:
        table, key, value = parse_override(text)
        if table not in CONFIG_CLASSES:
            continue  # run.* is handled with the run table
        names = {f.name for f in dataclasses.fields(CONFIG_CLASSES[table])}
        if key not in names:
            raise PresetError(f"--set {text}: {CONFIG_CLASSES[table].__name__} has no field {key!r}")
        values[table][key] = value
    return values


def _build(values: dict[str, dict[str, Any]]) -> dict[str, Any]:
    out = {}
    for table, cls in CONFIG_CLASSES.items():
        try:
            out[table] = cls(**values.get(table, {}))
        except (TypeError, ValueError) as exc:
            raise PresetError(f"[{table}] {exc}") from exc
    return out


def fresh_spec(*, preset: str | None = None, task: str | None = None, steps: int | None = None,
               seed: int | None = None, sets: tuple[str, ...] = (), init_from: str | None = None,
               trainer: str | None = None, inet: str | None = None) -> TrainSpec:
    """The spec of a new run from a preset or a task, with the command line's overrides.

    Raises:
        PresetError: no preset and no task, both disagreeing, an unknown key or a bad value.
    """
    sets = tuple(sets) + ((f"dqn.seed={seed}",) if seed is not None else ())
    if preset is not None:
        p = load_preset(preset, [s for s in sets if s.startswith("run.")])
        if task is not None and task != p.task:
            raise PresetError(f"--task {task}: preset {preset} trains {p.task}; drop --task or pick another preset")
    elif task is not None:
        run = {"task": task, "steps": DEFAULT_STEPS}
        for text in sets:
            table, key, value = parse_override(text)
            if table == "run":
                run[key] = value
        p = Preset(name="", version=0, description="", reproduces="", run={"trainer": "dqn", "element_cap": 100, **run})
    else:
        raise PresetError("say what to train: --preset NAME (see `qweb presets`) or --task T")
    _check_run(p.run)
    total = int(steps if steps is not None else p.run["steps"])
    configs = _build(_apply_sets(p, sets))
    configs["dqn"] = resolve_schedules(configs["dqn"], total)
    run_trainer = trainer or p.run.get("trainer", "dqn")
    if run_trainer not in ("dqn", "meta"):
        raise PresetError(f"run.trainer must be dqn or meta, not {run_trainer!r}")
    return TrainSpec(task=p.task, steps=total, configs=configs, trainer=run_trainer,
                     inet=inet or p.run.get("inet"), element_cap=int(p.run.get("element_cap", 100)),
                     label_names=p.run.get("label_names"), init_from=init_from or p.run.get("init_from"), preset=preset,
                     preset_version=p.version if preset else None, sets=tuple(sets))


MAX_ELEMENT_CAP = 10_000


def _check_run(run: dict[str, Any]) -> None:
    """The ``[run]`` keys a ``--task`` run or a ``--set run.*`` brings, checked as a preset's are."""
    for key, value in run.items():
        if key not in RUN_KEYS:
            raise PresetError(f"run.{key} is not a run key ({', '.join(RUN_KEYS)})")
        if value is not None and (not isinstance(value, RUN_KEYS[key]) or isinstance(value, bool)):
            raise PresetError(f"run.{key} must be {RUN_KEYS[key].__name__}, not {value!r}")
    if not 1 <= run.get("element_cap", 100) <= MAX_ELEMENT_CAP:
        raise PresetError(f"run.element_cap (--element-cap) must be within [1, {MAX_ELEMENT_CAP}], not {run['element_cap']}")
    if run.get("label_names") is not None and run["label_names"] not in LABEL_NAMES:
        raise PresetError(f"run.label_names must be one of {', '.join(LABEL_NAMES)}, not {run['label_names']!r}")
    if run.get("steps", 1) < 1:
        raise PresetError(f"run.steps must be at least 1, not {run['steps']}")


def configs_from_checkpoint(ckpt: Checkpoint) -> dict[str, Any]:
    """The config objects a checkpoint was trained with (one from before absolute schedules made absolute)."""
    saved = dict(ckpt.configs)
    saved["dqn"] = legacy_dqn_config(saved.get("dqn", {}), ckpt.extra)
    try:
        return {t: config_from_dict(cls, saved.get(t, {})) for t, cls in CONFIG_CLASSES.items()}
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint configs cannot be rebuilt: {exc}") from exc


def resumed_spec(ckpt: Checkpoint, *, steps: int | None = None, given: dict[str, Any] | None = None,
                 sets: tuple[str, ...] = ()) -> TrainSpec:
    """The spec of the run a checkpoint belongs to, continued to ``steps`` (default: its own).

    Args:
        ckpt: the run's checkpoint.pt.
        steps: a new end, which must lie past the checkpoint's step.
        given: options the command line gave besides ``--steps`` (name -> value); each must
            agree with the checkpoint.
        sets: ``--set`` overrides given; each must leave the saved config as it is.

    Raises:
        CheckpointError: naming the first option that differs from the checkpoint.
    """
    run = dict(ckpt.extra.get("run") or {})
    run.setdefault("task", ckpt.task)
    run.setdefault("steps", int(ckpt.extra.get("total_steps", ckpt.counters["global_step"])))
    configs = configs_from_checkpoint(ckpt)
    saved = {"task": run["task"], "preset": run.get("preset"), "seed": configs["dqn"].seed,
             "init_from": run.get("init_from"), "trainer": run.get("trainer", "dqn"), "inet": run.get("inet")}
    for name, value in (given or {}).items():
        if value is not None and value != saved.get(name):
            raise CheckpointError(
                f"--{name.replace('_', '-')} {value}: the run to resume has {saved.get(name)!r}; a resume reads its "
                f"config from checkpoint.pt and takes only a larger --steps (start a new run to change it)")
    values = {t: dataclasses.asdict(c) for t, c in configs.items()}
    for text in sets:
        table, key, value = parse_override(text)
        current = values.get(table, run).get(key, "<unset>")
        if current != value:
            raise CheckpointError(f"--set {text}: the run to resume has {table}.{key} = {current!r}; a resume "
                                  "changes nothing but --steps")
    step = int(ckpt.counters["global_step"])
    total = int(steps if steps is not None else run["steps"])
    if total <= step:
        raise CheckpointError(f"--steps {total}: the run is already at step {step}; give a larger --steps")
    return TrainSpec(task=run["task"], steps=total, configs=configs, trainer=run.get("trainer", "dqn"),
                     inet=run.get("inet"), element_cap=int(run.get("element_cap", 100)),
                     label_names=run.get("label_names"), init_from=run.get("init_from"),
                     preset=run.get("preset"), preset_version=run.get("preset_version"), sets=tuple(run.get("sets", ())))


def sets_from_flags(argv: list[str]) -> tuple[list[str], list[str]]:
    """Turn config flags of the old command line (``--augment-reward``, ``--n-steps 3``) into ``--set`` items.

    The benchmark scripts that made the rows before presets pass such flags; this keeps them
    runnable. Returns ``(argv without those flags, ["reward.augment=true", "dqn.n_steps=3", ...])``.
    """
    from trainers.run.config import PREFIXES, _flag

    table_of = {QWebConfig: "model", DQNConfig: "dqn", RewardConfig: "reward", CurriculumConfig: "curriculum"}
    flags: dict[str, tuple[str, str, type]] = {}
    for cls, table in table_of.items():
        prefix = PREFIXES.get(cls, "")
        for f in dataclasses.fields(cls):
            if f.name == "seed":
                continue
            flag = _flag(prefix, f)
            flags[flag] = (table, f.name, bool if f.type in ("bool", bool) else object)
            if f.type in ("bool", bool):
                flags["--no-" + flag[2:]] = (table, f.name, type(None))
    flags["--element-cap"] = ("run", "element_cap", object)
    rest, sets, i = [], [], 0
    while i < len(argv):
        token = argv[i]
        if token in flags:
            table, name, kind = flags[token]
            if kind is bool:
                sets.append(f"{table}.{name}=true")
            elif kind is type(None):
                sets.append(f"{table}.{name}=false")
            else:
                i += 1
                value = argv[i]
                sets.append(f"{table}.{name}={value if _is_toml_number(value) else _quote(value)}")
        else:
            rest.append(token)
        i += 1
    return rest, sets


def _is_toml_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
