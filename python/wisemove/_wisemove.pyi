"""Type stubs of the Rust extension module (crates/python).

python/tests/test_stubs.py checks them against the built module: the same public
names, and every function's and method's parameters (names, order, defaults)."""

import os
from typing import Any, Iterable, Literal, Mapping

import numpy as np
import numpy.typing as npt

Verdict = Literal["true", "false", "undecided"]
State = int | Mapping[str, bool] | Iterable[str]
#: A JSON object as a dict (scenario overrides, configurations, reports).
JsonObject = dict[str, Any]
StepResult = tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]

OBSERVATION_NAMES: list[str]
OPTION_OBSERVATION_NAMES: list[str]
AP_NAMES: list[str]
OPTION_NAMES: list[str]
PROFILES: list[str]
OUTCOMES: list[str]
#: Every world as ``(name, Gymnasium id)``, as the Rust worlds define them.
WORLDS: list[tuple[str, str]]
#: The world of a scenario that names none.
DEFAULT_WORLD: str

class FormulaError(ValueError):
    """A formula that does not parse; the message has a caret line under the error."""

    span: tuple[int, int]
    expected: str
    suggestions: list[str]
    formula: str

def next_seed(seed: int) -> int:
    """The seed of the episode after one of seed `seed` (SplitMix64)."""

def scenario_json(json: str | None = None) -> str:
    """The complete scenario (JSON text) for the overrides `json` (JSON text, as a
    scenario file); `ValueError` on a bad field."""

def merge_json(base: JsonObject, overrides: JsonObject, what: str = "scenario") -> JsonObject:
    """`overrides` over `base` (dicts key by key, anything else replaced), a new dict."""

def episode_trace(driver: str, seed: int, scenario: str | None = None) -> str:
    """The JSON Lines trace of `wisemove episode --driver D --seed S --trace`."""

def check_formula(formula: str, aps: list[str] | None = None) -> str:
    """The formula fully parenthesised; `FormulaError` if it does not parse."""

def train_low(
    option: str | None = None,
    out: str | None = None,
    steps: int | None = None,
    seed: int = 0,
    additional_ltl: bool = True,
    scenario: JsonObject | None = None,
    config: JsonObject | None = None,
    resume: str | None = None,
    checkpoint_every: int = 10_000,
    validations: int | None = None,
    validation_episodes: int = 200,
    validate_in_hierarchy: bool = False,
    params: JsonObject | None = None,
    spec: Spec | str | None = None,
    profile: str = "shaped",
) -> dict[str, Any]:
    """`wisemove train low` into `out` (or continue `resume`); a summary dict."""

def train_high(
    hierarchy: str | None = None,
    out: str | None = None,
    steps: int | None = None,
    seed: int = 0,
    config: JsonObject | None = None,
    resume: str | None = None,
    checkpoint_every: int = 2_000,
) -> dict[str, Any]:
    """`wisemove train high` into `out` (or continue `resume`); a summary dict."""

# sweeps (crates/python/src/sweep.rs): the pieces of `wisemove reproduce table2`
def stage_seed(seed: int, parts: list[int]) -> int: ...
def table2_trial_seed(seed: int, option: str, additional_ltl: bool, trial: int) -> int: ...
def table2_layout(
    options: list[str], additional_ltl: list[bool], trials: int, seed: int
) -> list[tuple[bool, str, int, int, str]]:
    """Table 2's trials in `reproduce table2`'s order: `(additional_ltl, option, trial, seed, name)`."""

def prepare_plan_dir(
    dir: str,
    what: str,
    plan_file: str,
    wanted: str,
    former: str | None = None,
    mismatch_hint: str | None = None,
) -> bool:
    """Makes `dir` ready for the plan `wanted` (JSON text); whether it held it already.
    `ValueError` says what is wrong, ending in `mismatch_hint` for another plan."""

def ddpg_config(config: JsonObject | None = None, option: str | None = None) -> JsonObject:
    """The whole `DdpgConfig` (a dict): `config`'s fields over `option`'s defaults."""

def table2_trial(
    dir: str,
    option: str,
    additional_ltl: bool,
    steps: int,
    seed: int,
    episodes: int,
    eval_seed: int,
    config: JsonObject | None = None,
    checkpoint_every: int = 10_000,
    profile: str = "verdict",
) -> float: ...
def table2_document(
    with_ltl: list[tuple[str, list[float], list[float], list[float | None]]],
    without_ltl: list[tuple[str, list[float], list[float], list[float | None]]],
    steps: int,
    episodes: int,
    trials: int,
    seed: int,
    evaluation_seed: int,
    profile: str,
    wall_seconds: float,
) -> JsonObject:
    """The document of `wisemove reproduce table2` (`table2.json`) as a dict."""

def table2_text(doc: JsonObject, trained: int, cached: int) -> str: ...
def table2_grid_text(points: list[tuple[str, JsonObject]], trained: int, cached: int) -> str: ...
def table2_png(path: str, doc: JsonObject) -> None: ...
def write_json_atomic(path: str, text: str) -> None:
    """Writes the JSON document `text` to `path` as it is, atomically (the workspace's
    one writer); `ValueError` if it is not JSON, `OSError` if the write fails."""

class World:
    """The world with continuous ego control (`[acc, psi_dot]`, physical units)."""

    def __init__(self, scenario: JsonObject | None = None) -> None: ...
    def reset(self, seed: int) -> npt.NDArray[np.float32]: ...
    def step(self, action: npt.ArrayLike) -> StepResult: ...
    def info(self) -> dict[str, Any]: ...
    def observation(self) -> npt.NDArray[np.float32]: ...
    def render(self, pixels_per_metre: float = 6.0) -> npt.NDArray[np.uint8]: ...
    @property
    def action_low(self) -> list[float]: ...
    @property
    def action_high(self) -> list[float]: ...
    @property
    def seed(self) -> int: ...
    @property
    def ego(self) -> tuple[float, float, float, float, float]: ...
    @property
    def step_count(self) -> int: ...
    @property
    def is_over(self) -> bool: ...
    @property
    def scenario(self) -> JsonObject: ...
    @property
    def rule_names(self) -> list[str]: ...

class VecWorld:
    """N worlds stepped in Rust with the GIL released; next-step autoreset."""

    def __init__(self, num_envs: int, scenario: JsonObject | None = None) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def seeds(self) -> list[int]: ...
    def reset(self, seed: int) -> npt.NDArray[np.float32]: ...
    def step(
        self, actions: npt.NDArray[np.float32] | npt.NDArray[np.float64]
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.int8],
        npt.NDArray[np.uint64],
        npt.NDArray[np.float64],
    ]: ...
    def render(self, index: int = 0, pixels_per_metre: float = 6.0) -> npt.NDArray[np.uint8]: ...

class OptionEnv:
    """One option's environment as `train low` trains it (normalised actions)."""

    obs_len: int
    def __init__(
        self,
        option: str,
        scenario: JsonObject | None = None,
        additional_ltl: bool = True,
        params: JsonObject | None = None,
        spec: Spec | str | None = None,
        profile: str = "shaped",
    ) -> None: ...
    def reset(self, seed: int) -> npt.NDArray[np.float32]: ...
    def step(self, action: npt.ArrayLike) -> StepResult: ...
    def info(self) -> dict[str, Any]: ...
    def render(self, pixels_per_metre: float = 6.0) -> npt.NDArray[np.uint8]: ...
    @property
    def option(self) -> str: ...
    @property
    def additional_ltl(self) -> bool: ...
    @property
    def seed(self) -> int: ...

class HighLevelEnv:
    """The high level over a hierarchy's options; one step one option execution."""

    def __init__(
        self,
        hierarchy: str | None = None,
        scenario: JsonObject | None = None,
        shield: bool | dict[str, Any] | None = None,
    ) -> None: ...
    def reset(self, seed: int) -> npt.NDArray[np.float32]: ...
    def step(self, action: int) -> StepResult: ...
    def observation(self) -> npt.NDArray[np.float32]: ...
    def action_mask(self) -> npt.NDArray[np.int8]: ...
    def info(self) -> dict[str, Any]: ...
    def render(self, pixels_per_metre: float = 6.0) -> npt.NDArray[np.uint8]: ...
    @property
    def violation_reward(self) -> float: ...
    @property
    def seed(self) -> int: ...

class Spec:
    """An options specification (every option's conditions and additional LTL), checked."""

    def __init__(self, path: str | os.PathLike[str] | None = None) -> None: ...
    @property
    def path(self) -> str | None: ...
    def formulas(self) -> list[tuple[str, str]]: ...
    def json(self) -> str:
        """The specification as JSON text (what a hierarchy file's `spec` holds)."""

class Monitor:
    """An exact incremental LTL3 monitor of one formula over named APs."""

    def __init__(self, formula: str, aps: list[str] | None = None) -> None: ...
    def step(self, state: State) -> Verdict: ...
    def run(self, states: Iterable[State]) -> list[Verdict]: ...
    @property
    def verdict(self) -> Verdict: ...
    def finite_verdict(self) -> bool: ...
    def reset(self) -> None: ...
    @property
    def aps(self) -> list[str]: ...
    @property
    def formula(self) -> str: ...
    def bits(self, state: State) -> int: ...

class Hierarchy:
    """A hierarchy file loaded (the programmed one without a path)."""

    def __init__(
        self,
        path: str | None = None,
        shield: bool | dict[str, Any] | None = None,
        model: str | None = None,
    ) -> None: ...
    def act(
        self,
        env: HighLevelEnv,
        mcts_iterations: int | None = None,
        mcts_depth: int | None = None,
        mcts_exploration: float | None = None,
    ) -> str: ...
    def episode(
        self,
        seed: int = 0,
        mcts_iterations: int | None = None,
        mcts_depth: int | None = None,
        mcts_exploration: float | None = None,
        trace: bool = False,
    ) -> dict[str, Any]: ...
    def evaluate(
        self,
        episodes: int = 1000,
        seed: int = 0,
        jobs: int = 1,
        mcts_iterations: int | None = None,
        mcts_depth: int | None = None,
        mcts_exploration: float | None = None,
        records: bool = False,
        episodes_out: str | None = None,
    ) -> JsonObject: ...
    def evaluate_option(
        self, option: str, episodes: int = 1000, seed: int = 0, jobs: int = 1
    ) -> JsonObject: ...
    @property
    def options(self) -> list[str]: ...
    @property
    def path(self) -> str | None: ...
    @property
    def config(self) -> JsonObject: ...
    @property
    def scenario(self) -> JsonObject: ...

def compare(
    hierarchies: list[str],
    episodes: int = 300,
    seed: int = 0,
    mcts: list[int] = ...,
    scenarios: list[str] = ...,
    jobs: int = 1,
    shield_rows: bool = True,
    models: list[str] = ...,
) -> dict[str, Any]: ...
def compare_table(report: dict[str, Any]) -> str: ...
