"""Hierarchies of options from Python: load, act, run and evaluate episodes (with
MCTS), and train low-level and high-level policies (``wisemove train low/high``)."""

from __future__ import annotations

import os
from typing import Any, Mapping

from . import _wisemove
from ._scenario import scenario_overrides
from .envs import HighLevelEnv

PathArg = str | os.PathLike[str]


class Hierarchy:
    """A hierarchy JSON file (programmed or learned policies, high level, planner,
    scenario, parameters); ``Hierarchy()`` is the all-programmed baseline.

    A malformed file, an unknown field or option, or a missing or corrupt policy file
    raises ``ValueError`` naming the file and the entry (``options.Stop.policy``).

    ``shield`` overrides the file's runtime shield (as ``--shield``/``--no-shield``
    do): ``True`` keeps the file's shield block or turns the default one on,
    ``False`` turns it off, and a dict is a shield block (``{"kind": "option",
    "copies": 8, "horizon_steps": 30, "max_unsafe_fraction": 0.0, "fallback":
    "Stop", "action": {"copies": 4, "horizon_steps": 20}}``, missing fields at
    those defaults; ``kind`` may be left out); a bad block raises ``ValueError``
    naming the field (``shield.copies``).

    ``model`` sets the prediction model MCTS and the shield simulate (as
    ``--model``): ``"oracle"`` (a re-seeded copy of the true world),
    ``"believed"`` (rebuilt from what the ego observes, the hidden rest drawn from
    the believed scenario, what it cannot see filled from the believed traffic),
    ``"believed_seen_only"`` (the same, trusting what it sees) or
    ``"constant_velocity"``; ``None`` keeps the file's.
    """

    def __init__(
        self,
        path: PathArg | None = None,
        shield: bool | Mapping[str, Any] | None = None,
        model: str | None = None,
    ) -> None:
        if isinstance(shield, Mapping):
            shield = dict(shield)
        self._core = _wisemove.Hierarchy(
            None if path is None else os.fspath(path), shield, model
        )

    @property
    def path(self) -> str | None:
        """The file (``None`` for the programmed hierarchy)."""
        return self._core.path

    @property
    def options(self) -> list[str]:
        """The options in the hierarchy."""
        return list(self._core.options)

    @property
    def config(self) -> dict[str, Any]:
        """The parsed file (paths resolved)."""
        return self._core.config

    def make_env(self, **kwargs: Any) -> HighLevelEnv:
        """The high-level environment over this hierarchy's options."""
        if self.path is None:
            return HighLevelEnv(**kwargs)
        return HighLevelEnv(hierarchy=self.path, **kwargs)

    def act(
        self,
        env: HighLevelEnv,
        mcts_iterations: int | None = None,
        mcts_depth: int | None = None,
        mcts_exploration: float | None = None,
    ) -> int:
        """The option index this hierarchy's high-level policy (or MCTS with
        ``mcts_iterations``) chooses on ``env``'s current state."""
        world = getattr(env, "unwrapped", env).world
        name = self._core.act(world, mcts_iterations, mcts_depth, mcts_exploration)
        return list(_wisemove.OPTION_NAMES).index(name)

    def episode(
        self,
        seed: int = 0,
        mcts_iterations: int | None = None,
        mcts_depth: int | None = None,
        mcts_exploration: float | None = None,
        trace: bool = False,
    ) -> dict[str, Any]:
        """One episode of ``seed`` (``outcome``, ``reason``, ``steps``,
        ``options_run``, ``terminations``; with ``trace=True`` the JSON Lines trace
        ``wisemove episode --hierarchy FILE --trace`` writes)."""
        return dict(
            self._core.episode(seed, mcts_iterations, mcts_depth, mcts_exploration, trace)
        )

    def evaluate(
        self,
        episodes: int = 1000,
        seed: int = 0,
        jobs: int = 1,
        mcts_iterations: int | None = None,
        mcts_depth: int | None = None,
        mcts_exploration: float | None = None,
        records: bool = False,
        episodes_out: PathArg | None = None,
    ) -> dict[str, Any]:
        """``episodes`` seeded episodes (seeds ``seed``…); the report of ``wisemove
        evaluate --hierarchy FILE --json`` (percentages, batches of 100, the
        failures' ``reasons``). The file's planner is used unless
        ``mcts_iterations`` overrides it (0: no search).

        ``records=True`` adds ``records`` to the report: one dict per episode
        (``seed``, ``outcome``, ``reason``, ``rule`` and ``formula`` or ``vehicle``
        and ``collision``, ``steps``, ``options``, with MCTS ``simulations``), the
        lines ``--episodes-out`` writes; ``episodes_out`` writes those lines to that
        file (its folder must exist)."""
        return self._core.evaluate(
            episodes,
            seed,
            jobs,
            mcts_iterations,
            mcts_depth,
            mcts_exploration,
            records,
            None if episodes_out is None else os.fspath(episodes_out),
        )

    def evaluate_option(
        self, option: str, episodes: int = 1000, seed: int = 0, jobs: int = 1
    ) -> dict[str, Any]:
        """The option in its own environment with this hierarchy's policy for it;
        the report of ``wisemove evaluate --option NAME --hierarchy FILE --json``."""
        return self._core.evaluate_option(option, episodes, seed, jobs)

    def __repr__(self) -> str:
        return f"Hierarchy({self.path!r})"


def train_low(
    option: str | None = None,
    out: PathArg | None = None,
    steps: int | None = None,
    seed: int = 0,
    additional_ltl: bool = True,
    scenario: str | os.PathLike[str] | Mapping[str, Any] | None = None,
    config: Mapping[str, Any] | None = None,
    resume: PathArg | None = None,
    checkpoint_every: int = 10_000,
    validations: int | None = None,
    validation_episodes: int = 200,
    validate_in_hierarchy: bool = False,
    params: Mapping[str, Any] | None = None,
    spec: Any = None,
    profile: str = "shaped",
) -> dict[str, Any]:
    """``wisemove train low``: DDPG on ``option``'s environment into ``out`` (policy,
    ``hierarchy.json``, checkpoint, metrics, ``run.json``, ``selection.json``), or
    continue the run in ``resume``. ``config`` is a dict of ``DdpgConfig`` fields
    over the option's defaults (nested dicts field by field); ``params`` a dict of
    the options' constants (a hierarchy file's ``params``: rewards, timeouts,
    starts) over their defaults, which the run trains and validates with and its
    ``hierarchy.json`` carries. The policy
    kept is the best of ``validations`` validations on ``validation_episodes``
    option episodes each (``validations=0``: the last; ``validate_in_hierarchy``:
    whole episodes of the programmed hierarchy with only this option learned;
    default 10 under the ``shaped`` profile, 0 under ``verdict`` and ``generic``).
    ``spec`` is the options specification (a :class:`wisemove.Spec` or a path; by
    default the one shipped for the scenario's world) and ``profile`` the training
    profile (one of ``wisemove._wisemove.PROFILES``: ``"shaped"``; ``"verdict"``,
    rewards from verdicts alone, the last policy kept; ``"generic"``, those plus
    the generic per-step penalty, the last policy kept). Returns ``dir``, ``steps``,
    ``episodes``, ``success_rate``, ``policy``, ``hierarchy`` and ``kept`` (the
    kept policy's ``step`` and validation ``success``, or ``None``)."""
    return dict(
        _wisemove.train_low(
            option,
            None if out is None else os.fspath(out),
            steps,
            seed,
            additional_ltl,
            scenario_overrides(scenario),
            None if config is None else dict(config),
            None if resume is None else os.fspath(resume),
            checkpoint_every,
            validations,
            validation_episodes,
            validate_in_hierarchy,
            None if params is None else dict(params),
            os.fspath(spec) if isinstance(spec, (str, os.PathLike)) else spec,
            profile,
        )
    )


def train_high(
    hierarchy: PathArg | None = None,
    out: PathArg | None = None,
    steps: int | None = None,
    seed: int = 0,
    config: Mapping[str, Any] | None = None,
    resume: PathArg | None = None,
    checkpoint_every: int = 2_000,
) -> dict[str, Any]:
    """``wisemove train high``: double DQN over the options of the hierarchy file
    into ``out``, or continue ``resume``. ``config`` is a dict of ``DqnConfig``
    fields over the high level's defaults (nested dicts field by field)."""
    return dict(
        _wisemove.train_high(
            None if hierarchy is None else os.fspath(hierarchy),
            None if out is None else os.fspath(out),
            steps,
            seed,
            None if config is None else dict(config),
            None if resume is None else os.fspath(resume),
            checkpoint_every,
        )
    )


def compare(
    hierarchies: PathArg | list[PathArg],
    episodes: int = 300,
    seed: int = 0,
    mcts: list[int] | tuple[int, ...] = (10, 100, 1000),
    scenarios: list[PathArg] | None = None,
    jobs: int = 1,
    shield_rows: bool = True,
    models: list[str] | tuple[str, ...] = (),
) -> dict[str, Any]:
    """``wisemove compare``: a grid of planners on the same ``episodes`` (seeds
    ``seed``…): each hierarchy's high level alone and with MCTS at each budget of
    ``mcts``, the programmed hierarchy and a random high level, each without and
    (``shield_rows``) with the runtime shield, on each of ``scenarios`` (default:
    each hierarchy's own). Returns the report ``--json`` writes (``groups`` of
    ``rows`` with success, violation, collision, timeout, time to goal, vetoes and
    the decision ``timing``); :func:`compare_table` prints it as the command does.
    ``models`` (``"oracle"``, ``"believed"``, ``"believed_seen_only"``, ``"constant_velocity"``) runs every
    row that simulates (MCTS, the shield) under each prediction model, as
    ``--model`` does."""
    if isinstance(hierarchies, (str, os.PathLike)):
        hierarchies = [hierarchies]
    return dict(
        _wisemove.compare(
            [os.fspath(h) for h in hierarchies],
            episodes,
            seed,
            list(mcts),
            [os.fspath(s) for s in scenarios or []],
            jobs,
            shield_rows,
            list(models),
        )
    )


def compare_table(report: Mapping[str, Any]) -> str:
    """The table ``wisemove compare`` prints for a :func:`compare` report."""
    return _wisemove.compare_table(dict(report))
