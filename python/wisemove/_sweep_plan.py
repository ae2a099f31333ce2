"""Sweep files: parsing, checking and expanding into runs (no Ray needed here).

A sweep file is a JSON object (every key optional; an unknown key is an error)::

    {
      "seed": 0,
      "train": {
        "options": ["KeepLane", "Stop", "Wait", "Follow", "ChangeLane"],
        "additional_ltl": [false, true],
        "trials": 10,
        "steps": 100000,
        "profile": "verdict",
        "ddpg": {},
        "grid": {}
      },
      "evaluate": {"episodes": 100, "seed": 0}
    }

``train.seeds`` (a list of training seeds, one per trial) may replace
``train.trials``; ``train.grid`` maps a ``DdpgConfig`` field (``batch_size``, or a
dotted path into a nested one: ``actor_adam.lr``, ``noise.sigma``) to the list of
values to try, and the sweep trains every trial at every point of the grid's
cartesian product. ``train.profile`` is the training profile of every run:
``verdict`` (the default, as ``wisemove reproduce table2``) or ``shaped``. See
docs/sweeps.md.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import json
import os
from dataclasses import dataclass, field
from typing import Any

from . import _wisemove

#: Run directories of a sweep without a grid: those of ``wisemove reproduce table2``.
TABLE2_DIR = "table2"
#: The settings of a sweep's output directory.
PLAN_FILE = "sweep.json"
#: Results of the runs finished so far, rewritten as each one finishes.
RESULTS_FILE = "results.json"
#: The table (the JSON of ``wisemove reproduce table2``, or one entry per grid point).
TABLE_FILE = "table2.json"
#: The chart of a sweep without a grid (per grid point: ``point-<g>/table2.png``).
CHART_FILE = "table2.png"
#: Each attempt of a run (its node and process), appended in its run directory.
ATTEMPTS_FILE = "sweep-attempts.jsonl"
#: The per-trial evaluation report ``wisemove reproduce table2`` writes.
EVALUATION_FILE = "evaluation.json"

_U64 = 2**64
#: The training profiles (``train.profile``; the first is the default), as the
#: Rust crate names them.
PROFILES = tuple(_wisemove.PROFILES)
#: The profile of a sweep directory whose ``sweep.json`` names none: sweeps
#: trained every run under it before the field existed.
_FORMER_PROFILE = "shaped"


class SweepError(ValueError):
    """A sweep file, flag or output directory that cannot be used (exit code 2)."""


@dataclass(frozen=True)
class Run:
    """One training run of a sweep: one trial of one cell at one grid point."""

    point: int
    additional_ltl: bool
    option: str
    trial: int
    seed: int
    dir: str
    #: The run's whole ``DdpgConfig`` (its option's defaults under the point's
    #: overrides), as ``_wisemove.ddpg_config`` checked it.
    config: dict[str, Any] = field(hash=False)
    #: Its place, e.g. ``point-1/with/Stop/trial-3`` (``with/Stop/trial-3`` without
    #: a grid).
    name: str

    @property
    def row(self) -> str:
        """``with`` or ``without`` (the additional LTL)."""
        return "with" if self.additional_ltl else "without"


@dataclass
class Sweep:
    """A checked sweep file: what to train and evaluate."""

    seed: int
    options: list[str]
    additional_ltl: list[bool]
    trials: int
    seeds: list[int] | None
    steps: int
    episodes: int
    eval_seed: int
    ddpg: dict[str, Any]
    grid: dict[str, list[Any]]
    #: The training profile of every run (``verdict`` or ``shaped``).
    profile: str = PROFILES[0]
    #: Full DdpgConfig per grid point (one point when there is no grid), over the
    #: plain defaults; each option's runs take the point's ``overrides`` over that
    #: option's own defaults (README.md lists where they differ), as
    #: ``wisemove reproduce``.
    configs: list[dict[str, Any]] = field(default_factory=list)
    #: Per grid point, the fields the sweep sets: ``train.ddpg`` with the point's
    #: grid values written in.
    overrides: list[dict[str, Any]] = field(default_factory=list)
    #: The grid value per point: ``{"actor_adam.lr": 0.001, ...}`` (``{}`` without).
    points: list[dict[str, Any]] = field(default_factory=list)

    def normalized(self) -> dict[str, Any]:
        """The sweep with every default filled in: what ``DIR/sweep.json`` holds and
        what a re-run into the same directory must match."""
        train: dict[str, Any] = {
            "options": self.options,
            "additional_ltl": self.additional_ltl,
            "steps": self.steps,
            "profile": self.profile,
            "ddpg": self.ddpg,
            "grid": self.grid,
        }
        if self.seeds is None:
            train["trials"] = self.trials
        else:
            train["seeds"] = self.seeds
        return {
            "seed": self.seed,
            "train": train,
            "evaluate": {"episodes": self.episodes, "seed": self.eval_seed},
        }

    def runs(self, out: str) -> list[Run]:
        """Every run, in the order of ``wisemove reproduce table2``'s trials (per grid
        point: without then with the additional LTL, options in the file's order,
        trials in order). Trial ``t`` of a cell has the same training seed at every
        grid point (a paired comparison of the points)."""
        runs = []
        for g in range(len(self.configs)):
            base = out if not self.grid else os.path.join(out, f"point-{g}")
            option_configs = {
                option: _wisemove.ddpg_config(self.overrides[g], option)
                for option in self.options
            }
            layout = _wisemove.table2_layout(
                list(self.options), list(self.additional_ltl), self.trials, self.seed
            )
            for ltl, option, t, seed, name in layout:
                runs.append(
                    Run(
                        name=name if not self.grid else f"point-{g}/{name}",
                        point=g,
                        additional_ltl=ltl,
                        option=option,
                        trial=t,
                        seed=self.seeds[t] if self.seeds is not None else seed,
                        dir=os.path.join(base, TABLE2_DIR, *name.split("/")),
                        config=option_configs[option],
                    )
                )
        return runs


def _where(source: str, path: str) -> str:
    return f"{source}: {path}" if path else source


def _check_keys(obj: Any, allowed: set[str], source: str, path: str) -> dict[str, Any]:
    if not isinstance(obj, dict):
        raise SweepError(f"{_where(source, path or '(top level)')}: must be a JSON object, got {_kind(obj)}")
    unknown = [k for k in obj if k not in allowed]
    if unknown:
        key = f"{path}.{unknown[0]}" if path else unknown[0]
        raise SweepError(
            f"{source}: {key}: unknown field (known: {', '.join(sorted(allowed))})"
        )
    return obj


def _kind(v: Any) -> str:
    if isinstance(v, bool):
        return f"the boolean {json.dumps(v)}"
    if v is None:
        return "null"
    if isinstance(v, (int, float)):
        return f"the number {json.dumps(v)}"
    if isinstance(v, str):
        return f"the string {json.dumps(v)}"
    if isinstance(v, list):
        return "a list"
    return "an object"


def _int(v: Any, source: str, path: str, low: int, high: int = _U64 - 1) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
        raise SweepError(f"{source}: {path}: must be an integer in [{low}, {high}], got {_kind(v)}")
    return v


def _set_path(config: dict[str, Any], dotted: str, value: Any, source: str, where: str) -> None:
    parts = dotted.split(".")
    node: Any = config
    for i, part in enumerate(parts):
        if not isinstance(node, dict) or part not in node:
            known = ", ".join(sorted(node)) if isinstance(node, dict) else "none: not an object"
            raise SweepError(
                f"{source}: {where}: unknown DdpgConfig field {'.'.join(parts[: i + 1])!r} (known here: {known})"
            )
        if i == len(parts) - 1:
            node[part] = copy.deepcopy(value)
        else:
            if node[part] is None:
                raise SweepError(f"{source}: {where}: {'.'.join(parts[: i + 1])} is null, not an object")
            node = node[part]


def _write_path(overrides: dict[str, Any], dotted: str, value: Any) -> None:
    """Sets the dotted field in ``overrides``, creating the objects on the way (the
    path was checked against a full configuration already)."""
    parts = dotted.split(".")
    node = overrides
    for part in parts[:-1]:
        if not isinstance(node.get(part), dict):
            node[part] = {}
        node = node[part]
    node[parts[-1]] = copy.deepcopy(value)


def _ddpg(config: dict[str, Any], source: str, where: str) -> dict[str, Any]:
    try:
        return _wisemove.ddpg_config(config)
    except ValueError as e:
        raise SweepError(f"{source}: {where}: {e}") from None


def parse(doc: Any, source: str) -> Sweep:
    """Checks the parsed sweep file ``doc`` (from ``source``, named in errors)."""
    top = _check_keys(doc, {"seed", "train", "evaluate", "description"}, source, "")
    if "description" in top and not isinstance(top["description"], str):
        raise SweepError(f"{source}: description: must be a string, got {_kind(top['description'])}")
    seed = _int(top.get("seed", 0), source, "seed", 0)
    train = _check_keys(
        top.get("train", {}),
        {"options", "additional_ltl", "trials", "seeds", "steps", "profile", "ddpg", "grid"},
        source,
        "train",
    )
    evaluate = _check_keys(top.get("evaluate", {}), {"episodes", "seed"}, source, "evaluate")

    known = list(_wisemove.OPTION_NAMES)
    options = train.get("options", known)
    if not isinstance(options, list) or not options:
        raise SweepError(f"{source}: train.options: must be a non-empty list of option names, got {_kind(options)}")
    for i, name in enumerate(options):
        if name not in known:
            raise SweepError(
                f"{source}: train.options[{i}]: unknown option {json.dumps(name)} (known: {', '.join(known)})"
            )
    if len(set(options)) != len(options):
        raise SweepError(f"{source}: train.options: lists an option twice")

    ltl = train.get("additional_ltl", [False, True])
    if isinstance(ltl, bool):
        ltl = [ltl]
    if not isinstance(ltl, list) or not ltl or not all(isinstance(v, bool) for v in ltl):
        raise SweepError(
            f"{source}: train.additional_ltl: must be true, false or a non-empty list of them, got {_kind(ltl)}"
        )
    if len(set(ltl)) != len(ltl):
        raise SweepError(f"{source}: train.additional_ltl: lists a value twice")

    seeds = None
    if "seeds" in train:
        if "trials" in train:
            raise SweepError(f"{source}: train: give trials or seeds, not both")
        seeds = train["seeds"]
        if not isinstance(seeds, list) or not seeds:
            raise SweepError(f"{source}: train.seeds: must be a non-empty list of seeds, got {_kind(seeds)}")
        seeds = [_int(s, source, f"train.seeds[{i}]", 0) for i, s in enumerate(seeds)]
        trials = len(seeds)
    else:
        trials = _int(train.get("trials", 10), source, "train.trials", 1, 1_000_000)
    steps = _int(train.get("steps", 100_000), source, "train.steps", 1, 10**12)
    profile = train.get("profile", PROFILES[0])
    if profile not in PROFILES:
        raise SweepError(
            f"{source}: train.profile: must be one of {', '.join(map(json.dumps, PROFILES))}, got {_kind(profile)}"
        )
    episodes = _int(evaluate.get("episodes", 100), source, "evaluate.episodes", 1, 10**9)
    eval_seed = _int(evaluate.get("seed", seed), source, "evaluate.seed", 0)

    ddpg = train.get("ddpg", {})
    if not isinstance(ddpg, dict):
        raise SweepError(f"{source}: train.ddpg: must be a JSON object of DdpgConfig fields, got {_kind(ddpg)}")
    base = _ddpg(ddpg, source, "train.ddpg")

    grid = train.get("grid", {})
    if not isinstance(grid, dict):
        raise SweepError(f"{source}: train.grid: must be a JSON object (field: list of values), got {_kind(grid)}")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SweepError(f"{source}: train.grid.{key}: must be a non-empty list of values, got {_kind(values)}")
    keys = list(grid)
    configs, points, overrides = [], [], []
    for combo in itertools.product(*(range(len(grid[k])) for k in keys)):
        config = copy.deepcopy(base)
        override = copy.deepcopy(ddpg)
        point = {}
        for key, i in zip(keys, combo):
            value = grid[key][i]
            _set_path(config, key, value, source, f"train.grid.{key}[{i}]")
            _write_path(override, key, value)
            point[key] = value
        where = "train.grid " + " ".join(f"{k}={json.dumps(v)}" for k, v in point.items())
        configs.append(_ddpg(config, source, where) if keys else config)
        points.append(point)
        overrides.append(override)
    if len({json.dumps(c, sort_keys=True) for c in configs}) != len(configs):
        raise SweepError(f"{source}: train.grid: two points give the same DdpgConfig (a value listed twice?)")
    return Sweep(
        seed=seed,
        options=list(options),
        additional_ltl=[v for v in (False, True) if v in ltl],
        trials=trials,
        seeds=seeds,
        steps=steps,
        episodes=episodes,
        eval_seed=eval_seed,
        ddpg=ddpg,
        grid=grid,
        profile=profile,
        configs=configs,
        points=points,
        overrides=overrides,
    )


def load(path: str) -> Sweep:
    """Reads and checks the sweep file at ``path``."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise SweepError(f"{path}: cannot read it: {e.strerror or e}") from None
    except UnicodeDecodeError as e:
        raise SweepError(f"{path}: not UTF-8 text: {e}") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise SweepError(f"{path}: not JSON: line {e.lineno} column {e.colno}: {e.msg}") from None
    return parse(doc, path)


def override(sweep: Sweep, trials: int | None = None, profile: str | None = None) -> Sweep:
    """``sweep`` with the command line's ``--trials`` and ``--profile`` (when
    given) over its file's ``train.trials`` and ``train.profile``; ``SweepError``
    for a value out of range or ``--trials`` over a file that lists ``seeds``."""
    if trials is not None:
        if isinstance(trials, bool) or not isinstance(trials, int) or not 1 <= trials <= 1_000_000:
            raise SweepError(f"--trials must be an integer in [1, 1000000], got {trials!r}")
        if sweep.seeds is not None:
            raise SweepError("--trials: the sweep file lists train.seeds (one per trial); give one or the other")
        sweep = dataclasses.replace(sweep, trials=trials)
    if profile is not None:
        if profile not in PROFILES:
            raise SweepError(f"--profile must be one of {', '.join(PROFILES)}, got {profile!r}")
        sweep = dataclasses.replace(sweep, profile=profile)
    return sweep


def prepare_out(out: str, sweep: Sweep) -> bool:
    """Makes ``out`` ready for ``sweep``: creates it (or checks it holds the same
    sweep), writes ``sweep.json``; whether it held the sweep already. Raises
    ``SweepError`` for a file, an unwritable place, a directory of something else
    or of another sweep. The check is ``reproduce``'s own
    (``_wisemove.prepare_plan_dir``); a sweep file from before profiles existed
    was a ``shaped`` one."""
    former = {"train": {"profile": _FORMER_PROFILE}}
    try:
        return _wisemove.prepare_plan_dir(
            out,
            "sweep",
            PLAN_FILE,
            json.dumps(sweep.normalized()),
            json.dumps(former),
            "use the same sweep file or another --out",
        )
    except ValueError as e:
        raise SweepError(f"--out {out}: {e}") from None


def write_json(path: str, value: Any) -> None:
    """Writes ``value`` as pretty JSON (two-space indent) and a newline to
    ``path``, atomically, through the workspace's one writer
    (``_wisemove.write_json_atomic``: a temporary sibling, fsynced, renamed over
    ``path``, the folder fsynced). ``OSError`` if it cannot be written."""
    _wisemove.write_json_atomic(path, json.dumps(value, indent=2) + "\n")


def finished_success(run: Run) -> float | None:
    """The success (%) of a run whose evaluation is in its directory, else ``None``."""
    path = os.path.join(run.dir, EVALUATION_FILE)
    try:
        with open(path, encoding="utf-8") as f:
            return float(json.load(f)["success"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
