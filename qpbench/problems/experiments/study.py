"""A study: closed-loop episodes over a grid and/or random samples of scenario parameters.

A study is a small TOML file (``qpbench sweep studies/ch4_monte_carlo.toml``) or the same
fields given as flags::

    name = "ch4-eps"
    scenarios = ["ch4-single-obstacle"]
    solvers = ["network", "daqp"]      # "network": the chapter's own network (its loop_network)
    duration = 15.0                    # s; default each scenario's own
    claims = ["ch4-distance"]          # book claims judged on every episode
    reference = "daqp"                 # optional: per-tick gap to the exact optimum
    criteria = ["min_obstacle_distance >= 0.099"]   # [SCENARIO:] METRIC OP NUMBER, judged likewise

    [grid]                             # every combination of these values
    eps = [1e-4, 1e-3, 1e-2]

    [random]                           # `count` draws per grid point, from `seed`
    count = 100
    seed = 0
    "obstacles.0.position.0" = {uniform = [-0.2, 0.0]}
    "theta0.1" = {normal = [-1.047, 0.05]}

A parameter is a field of the scenario's dataclass, reached by a dotted path through fields,
tuple entries and array entries (``eps``, ``g.gain``, ``obstacles.0.position.1``,
``a_hat0.2``); a value replaces the field (a list for a whole array). Distributions:
``uniform``, ``loguniform`` ``[low, high]``, ``normal`` ``[mean, std]``, ``choice [values]``.
Each episode is one scenario run once with one solver at one parameter point
(:mod:`qpbench.problems.experiments.sweep` runs them).
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import operator
import re
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from qpbench.defaults import MAX_EPISODES
from qpbench.exceptions import QPBenchError
from qpbench.problems.book import SCENARIOS, get_chapter, get_scenario
from qpbench.problems.experiments.claims import CLAIMS
from qpbench.problems.loop.scenario import Scenario

#: The solver name that stands for each scenario's chapter network (its ``loop_network``).
NETWORK = "network"
#: Distributions of ``[random]`` and how each draws from ``rng`` with its two numbers (or values).
DISTRIBUTIONS: dict[str, Callable[[np.random.Generator, list], Any]] = {
    "uniform": lambda rng, a: float(rng.uniform(a[0], a[1])),
    "loguniform": lambda rng, a: float(np.exp(rng.uniform(np.log(a[0]), np.log(a[1])))),
    "normal": lambda rng, a: float(rng.normal(a[0], a[1])),
    "choice": lambda rng, a: a[int(rng.integers(len(a)))],
}
OPERATORS: dict[str, Callable[[float, float], bool]] = {
    ">=": operator.ge,
    "<=": operator.le,
    ">": operator.gt,
    "<": operator.lt,
}
_CRITERION = re.compile(
    r"^\s*(?:([\w.-]+)\s*:\s*)?([A-Za-z_][\w.-]*)\s*(>=|<=|>|<)\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?inf)\s*$"
)
KNOWN_FIELDS = (
    "name",
    "description",
    "scenarios",
    "solvers",
    "duration",
    "claims",
    "criteria",
    "grid",
    "random",
    "profile",
    "reference",
)


class StudyError(QPBenchError):
    """A study file or flag that qpbench cannot run, with what is wrong in it."""


@dataclass(frozen=True)
class Criterion:
    """``[SCENARIO:] METRIC OP VALUE``, judged on the episodes of ``scenario`` (all when empty);
    a metric the episode does not have does not hold."""

    text: str
    scenario: str
    metric: str
    op: str
    value: float

    @classmethod
    def parse(cls, text: str) -> Criterion:
        """The criterion written ``[SCENARIO:] METRIC OP NUMBER`` (``>=``, ``<=``, ``>``, ``<``)."""
        match = _CRITERION.match(text) if isinstance(text, str) else None
        if match is None:
            raise StudyError(
                f"criteria: {text!r} is not [SCENARIO:] METRIC OP NUMBER (e.g. 'min_obstacle_distance >= 0.099')"
            )
        return cls(text.strip(), match[1] or "", match[2], match[3], float(match[4]))

    def holds(self, metrics: Mapping[str, float]) -> bool:
        """Whether the episode's ``metrics`` meet it."""
        value = metrics.get(self.metric, math.nan)
        return not math.isnan(value) and OPERATORS[self.op](value, self.value)


@dataclass(frozen=True)
class Episode:
    """One closed-loop run of a study: a scenario, a solver, a parameter point.

    Attributes
    ----------
    key :
        ``SCENARIO/SOLVER/INDEX``, unique in the study (its journal key).
    params :
        Parameter path to value, as applied to the scenario.
    """

    key: str
    scenario: str
    solver: str
    index: int
    params: dict[str, Any]


@dataclass(frozen=True)
class Study:
    """A study (module docstring): what to run, over which parameters, judged how.

    ``grid`` maps a parameter path to its values, ``random`` to its distribution and arguments;
    ``claims`` are claim keys (:data:`~qpbench.problems.experiments.claims.CLAIMS`), ``duration`` overrides
    each scenario's (s), ``profile`` is the solvers' tolerance profile; a ``reference`` solver
    is solved alongside every tick for the gap to the exact optimum (rad/s).
    """

    name: str
    scenarios: tuple[str, ...]
    solvers: tuple[str, ...]
    grid: dict[str, list] = field(default_factory=dict)
    random: dict[str, tuple[str, list]] = field(default_factory=dict)
    count: int = 1
    seed: int = 0
    duration: float | None = None
    claims: tuple[str, ...] = ()
    criteria: tuple[Criterion, ...] = ()
    description: str = ""
    profile: str = "mid"
    reference: str = ""

    def points(self) -> list[dict[str, Any]]:
        """Every parameter point: each grid combination with each of the ``count`` random draws
        (the same draws at every grid point, and for every scenario and solver)."""
        rng = np.random.default_rng(self.seed)
        draws = [
            {path: DISTRIBUTIONS[kind](rng, args) for path, (kind, args) in self.random.items()}
            for _ in range(self.count if self.random else 1)
        ]
        names = list(self.grid)
        return [
            {**dict(zip(names, values)), **draw}
            for values in itertools.product(*(self.grid[name] for name in names))
            for draw in draws
        ]

    def episodes(self) -> list[Episode]:
        """Every episode, scenario by scenario, solver by solver, point by point."""
        points = self.points()
        return [
            Episode(f"{scenario}/{solver}/{i:05d}", scenario, solver, i, params)
            for scenario in self.scenarios
            for solver in self.solvers
            for i, params in enumerate(points)
        ]

    def is_numeric(self, path: str) -> bool:
        """Whether grid parameter ``path`` takes numbers (``eps``), not names (``g.kind``) or arrays."""
        return all(_kind(value) == "number" for value in self.grid.get(path, [None]))

    @property
    def parameters(self) -> tuple[str, ...]:
        """The parameter paths, grid ones first."""
        return (*self.grid, *self.random)

    def as_dict(self) -> dict[str, Any]:
        """The study as its TOML fields (kept beside the episodes; :func:`study_from_dict` reads it back)."""
        random = {path: {kind: args} for path, (kind, args) in self.random.items()}
        return {
            "name": self.name,
            "description": self.description,
            "scenarios": list(self.scenarios),
            "solvers": list(self.solvers),
            "duration": self.duration,
            "profile": self.profile,
            "claims": list(self.claims),
            "criteria": [c.text for c in self.criteria],
            "reference": self.reference,
            "grid": self.grid,
            "random": {"count": self.count, "seed": self.seed, **random} if random else {},
        }

    @property
    def fingerprint(self) -> str:
        """Hash of what decides the episodes' results (a resumed sweep must match it)."""
        data = {k: v for k, v in self.as_dict().items() if k != "description"}
        return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]


def load_study(path: str | Path, max_episodes: int | None = MAX_EPISODES) -> Study:
    """The study in the TOML file ``path`` (at most ``max_episodes`` episodes: :func:`study_from_dict`).

    Raises
    ------
    StudyError
        If the file is missing, not TOML, or any field is wrong (the message names it).
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise StudyError(f"{path}: cannot read the study ({error.strerror or error})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise StudyError(f"{path}: not a TOML study file ({error})") from None
    except RecursionError:  # tomllib parses nested arrays recursively
        raise StudyError(f"{path}: not a TOML study file (nested too deeply)") from None
    try:
        return study_from_dict({"name": path.stem, **data}, max_episodes)
    except StudyError as error:
        raise StudyError(f"{path}: {error}") from None


def study_from_dict(data: Mapping[str, Any], max_episodes: int | None = MAX_EPISODES) -> Study:
    """The study of the TOML fields ``data`` (module docstring), checked: every grid value and
    every ``choice`` value fits every scenario, a parameter's values are of one kind (numbers,
    names or arrays: a column of one type), and the study has at most ``max_episodes`` episodes
    (None: no limit; a study read back only to report on it).

    Raises
    ------
    StudyError
        Naming the field that is wrong and what was expected.
    """
    unknown = sorted(set(data) - set(KNOWN_FIELDS))
    if unknown:
        raise StudyError(f"unknown field(s) {unknown}, expected some of {list(KNOWN_FIELDS)}")
    scenarios = _names(data, "scenarios", sorted(SCENARIOS))
    solvers = _strings(data, "solvers")
    claims = _names(data, "claims", [c.key for c in CLAIMS], required=False)
    criteria = tuple(Criterion.parse(text) for text in _strings(data, "criteria", required=False))
    for criterion in criteria:
        if criterion.scenario and criterion.scenario not in scenarios:
            raise StudyError(f"criteria: {criterion.text!r} names '{criterion.scenario}', not one of {list(scenarios)}")
    grid = _table(data, "grid")
    for path, values in grid.items():
        if not isinstance(values, list) or not values:
            raise StudyError(f"grid.{path}: expected a non-empty list of values, got {values!r}")
        _one_kind(f"grid.{path}", values)
    random = dict(_table(data, "random"))
    count, seed = random.pop("count", 1), random.pop("seed", 0)
    for name, value in (("random.count", count), ("random.seed", seed)):
        if not isinstance(value, int) or isinstance(value, bool) or value < (1 if name == "random.count" else 0):
            raise StudyError(f"{name}: expected an integer >= {1 if name == 'random.count' else 0}, got {value!r}")
    distributions = {path: _distribution(path, spec) for path, spec in random.items()}
    for path, (kind, args) in distributions.items():
        if kind == "choice":
            _one_kind(f"random.{path}", args)
    episodes = len(scenarios) * len(solvers) * math.prod(len(values) for values in grid.values()) * count
    if max_episodes is not None and episodes > max_episodes:
        raise StudyError(
            f"the study has {episodes:,} episodes, more than the limit of {max_episodes:,} "
            "(qpbench sweep --max-episodes N raises it)"
        )
    duration = data.get("duration")
    if duration is not None and not (
        isinstance(duration, int | float) and not isinstance(duration, bool) and 0 < duration <= 3600
    ):
        raise StudyError(f"duration: expected seconds in (0, 3600], got {duration!r}")
    profile = data.get("profile", "mid")
    if profile not in ("low", "mid", "high"):
        raise StudyError(f"profile: expected low, mid or high, got {profile!r}")
    study = Study(
        name=_name(data.get("name")),
        scenarios=scenarios,
        solvers=solvers,
        grid=grid,
        random=distributions,
        count=count,
        seed=seed,
        duration=None if duration is None else float(duration),
        claims=claims,
        criteria=criteria,
        description=str(data.get("description", "")),
        profile=profile,
        reference=_reference(data.get("reference", "")),
    )
    for key in claims:
        claim = next(c for c in CLAIMS if c.key == key)
        if claim.missing:
            raise StudyError(f"claims: '{key}' is not measurable yet ({claim.missing})")
        if len(claim.scenarios) != 1 or claim.scenarios[0] not in scenarios:
            raise StudyError(
                f"claims: '{key}' is measured on {list(claim.scenarios)}; a study judges the claims measured on "
                f"one of its scenarios ({list(scenarios)})"
            )
    first = replace(study, grid={path: values[:1] for path, values in grid.items()}, count=1).points()[0]
    for scenario in study.scenarios:  # every parameter path and value fits every scenario
        for path, values in grid.items():
            for value in values:
                scenario_at(scenario, {path: value})
        for path, (kind, args) in distributions.items():
            for value in args if kind == "choice" else ():
                scenario_at(scenario, {path: value})
        scenario_at(scenario, first, study.duration)  # the first point (and draw) as a whole
    return study


def _kind(value: Any) -> str:
    """What a parameter value is: a number, a name, an array (or another type, by its name)."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return "number"
    return {str: "name", list: "array", bool: "true/false"}.get(type(value), type(value).__name__)


def _one_kind(where: str, values: list) -> None:
    """Refuse ``values`` of more than one kind (numbers, names, arrays): a parquet column has one type."""
    kinds = sorted({_kind(value) for value in values})
    if len(kinds) > 1:
        raise StudyError(f"{where}: mixes {' and '.join(kinds)} values ({values!r}); expected values of one kind")


def scenario_at(name: str, params: Mapping[str, Any], duration: float | None = None) -> Scenario:
    """Scenario ``name`` with each parameter path of ``params`` set (and ``duration``, if given).

    Raises
    ------
    StudyError
        If a path does not lead to a number, array entry or array of the scenario, or a value
        does not fit it.
    """
    scenario = get_scenario(name)
    for path, value in params.items():
        scenario = _with_value(scenario, path.split("."), value, f"{name}: parameter '{path}'")
    return replace(scenario, duration=duration) if duration is not None else scenario  # type: ignore[type-var]


def parameter_value(name: str, path: str) -> Any:
    """The value of the parameter ``path`` in scenario ``name`` as the book (or qpbench) sets it."""
    value: Any = get_scenario(name)
    for part in path.split("."):
        value = value[int(part)] if isinstance(value, tuple | np.ndarray) else getattr(value, part)
    return value.tolist() if isinstance(value, np.ndarray) else value


@functools.cache
def solver_for(solver: str, scenario: str) -> str:
    """The solver name an episode runs: :data:`NETWORK` is the scenario's chapter network."""
    return get_chapter(SCENARIOS[scenario]().chapter).loop_network if solver == NETWORK else solver


def _with_value(obj: Any, path: list[str], value: Any, where: str) -> Any:
    head, rest = path[0], path[1:]
    if is_dataclass(obj) and not isinstance(obj, type):
        names = [f.name for f in fields(obj)]
        if head not in names:
            raise StudyError(f"{where}: {type(obj).__name__} has no field '{head}' (fields: {', '.join(names)})")
        child = getattr(obj, head)
        new = _with_value(child, rest, value, where) if rest else _coerce(child, value, where)
        return replace(obj, **{head: new})
    if isinstance(obj, tuple | np.ndarray):
        if not head.isdigit() or int(head) >= len(obj):
            raise StudyError(f"{where}: '{head}' is not an index below {len(obj)}")
        i = int(head)
        new = _with_value(obj[i], rest, value, where) if rest else _coerce(obj[i], value, where)
        if isinstance(obj, tuple):
            return (*obj[:i], new, *obj[i + 1 :])
        array = obj.copy()
        array[i] = new
        return array
    raise StudyError(f"{where}: cannot go into '{head}' of a {type(obj).__name__}")


def _coerce(current: Any, value: Any, where: str) -> Any:
    """``value`` in the type of the field it replaces."""
    if isinstance(current, bool) or isinstance(value, bool):
        raise StudyError(f"{where}: true/false is not a parameter value")
    if isinstance(current, int | float | np.floating):
        if not isinstance(value, int | float) or not math.isfinite(value):
            raise StudyError(f"{where}: expected a finite number, got {value!r}")
        return float(value)
    if isinstance(current, np.ndarray):
        array = np.asarray(value, dtype=float) if _numeric(value) else None
        if array is None or array.shape != current.shape or not np.all(np.isfinite(array)):
            raise StudyError(
                f"{where}: expected {current.shape[0] if current.ndim else ''} finite numbers "
                f"(shape {current.shape}), got {value!r}"
            )
        return array
    if isinstance(current, str) and isinstance(value, str):
        return value
    raise StudyError(f"{where}: a {type(current).__name__} cannot be set from {value!r}; set one of its numbers")


def _numeric(value: Any) -> bool:
    if isinstance(value, list):
        return all(_numeric(v) for v in value)
    return isinstance(value, int | float) and not isinstance(value, bool)


def _distribution(path: str, spec: Any) -> tuple[str, list]:
    if not (isinstance(spec, dict) and len(spec) == 1 and next(iter(spec)) in DISTRIBUTIONS):
        raise StudyError(f"random.{path}: expected one of {{{', '.join(f'{k} = [...]' for k in DISTRIBUTIONS)}}}")
    kind, args = next(iter(spec.items()))
    if kind == "choice":
        if not isinstance(args, list) or not args:
            raise StudyError(f"random.{path}: choice needs a non-empty list of values")
        return kind, args
    if not (isinstance(args, list) and len(args) == 2 and _numeric(args)):
        raise StudyError(f"random.{path}: {kind} needs two numbers, got {args!r}")
    low, high = args
    if (kind in ("uniform", "loguniform") and not low < high) or (kind == "loguniform" and low <= 0):
        raise StudyError(f"random.{path}: {kind} needs {'0 < ' if kind == 'loguniform' else ''}low < high, got {args}")
    if kind == "normal" and high < 0:
        raise StudyError(f"random.{path}: normal needs a standard deviation >= 0, got {high}")
    return kind, [float(low), float(high)]


def _reference(value: Any) -> str:
    if not isinstance(value, str):
        raise StudyError(f"reference: expected a solver name, got {value!r}")
    return value


def _name(value: Any) -> str:
    if not isinstance(value, str) or not re.fullmatch(r"[A-Za-z0-9][\w.-]*", value):
        raise StudyError(f"name: expected letters, digits, '.', '_' or '-', got {value!r}")
    return value


def _strings(data: Mapping[str, Any], key: str, required: bool = True) -> tuple[str, ...]:
    value = data.get(key, [] if not required else None)
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value) or (required and not value):
        raise StudyError(f"{key}: expected a {'non-empty ' if required else ''}list of names, got {value!r}")
    return tuple(dict.fromkeys(value))


def _names(data: Mapping[str, Any], key: str, known: list[str], required: bool = True) -> tuple[str, ...]:
    names = _strings(data, key, required)
    unknown = [name for name in names if name not in known]
    if unknown:
        raise StudyError(f"{key}: unknown {unknown}, expected some of {known}")
    return names


def _table(data: Mapping[str, Any], key: str) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise StudyError(f"{key}: expected a table ([{key}]), got {value!r}")
    return dict(value)
