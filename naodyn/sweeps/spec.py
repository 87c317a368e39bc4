"""The specification of a parameter sweep (``naodyn sweep SPEC.toml``): what to walk, how to sample, what to vary.

A spec is a TOML file (UTF-8) of three tables, every key optional except ``samples.count`` for ``random`` and
``latin``::

    walk = { gait = "table6.1", model = "thesis-legs", controller = "pid", pattern = "cycloidal", dt = 0.001 }
    samples = { method = "random", count = 64, seed = 11 }   # random | latin | grid
    [vary]                          # [low, high] for random/latin; a list of values for grid
    "gait.f_c" = [0.03, 0.05]       # any GaitParameters field, m or s (gait.steps: integers)
    "gains.kp" = [0.5, 2.0]         # factor on the controller's gains (also gains.kv, gains.ki)
    "model.mass" = [0.9, 1.1]       # factor on every link's mass and rotational inertia
    "model.com_x" = [-0.005, 0.005] # m, added to every link's CoM (also model.com_y, model.com_z)
    "start.perturb" = [0.0, 0.01]   # initial joint error, rad (a seeded uniform offset, as naodyn walk --perturb)

``walk`` takes the fields of :class:`naodyn.sim.settings.WalkSettings` (gait, model, controller, integrator, dt,
steps, saturate, perturb, seed, pattern) on a leg chain (:data:`naodyn.models.CHAIN_MODELS`); a gait file's relative
path is relative to the spec. ``samples.seed`` seeds NumPy's Generator: ``random`` draws each parameter uniformly in
[low, high]; ``latin`` is a Latin hypercube (each parameter's range cut into ``count`` equal strata, one sample in
each, the strata of the parameters paired by independent random permutations); ``grid`` is the Cartesian product of
the lists (the first key varies slowest; no ``count``). Integer parameters (``gait.steps``) are drawn uniformly among
the integers of [low, high]. ``start.perturb`` gets a seed per sample, derived from ``samples.seed`` and the sample
index (:func:`perturb_seed`), so a sample is the same walk in any chunk and on any machine.

:func:`load` reads and checks a file: every bad key or value raises a :class:`~naodyn.errors.NaodynError` on one line
naming the file, the key, the value and the valid choices or range. A varied gait value that the gait rejects in one
sample (a reach or balance limit of :class:`~naodyn.gait.GaitParameters`) is not an error of the spec: that walk's
row says why (:mod:`naodyn.sweeps.evaluate`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from naodyn import gait, validation
from naodyn.errors import InvalidChoice, InvalidSweepSpec, MissingParameter, NaodynError, OutOfRange
from naodyn.fileio.files import read_text
from naodyn.gait.gait_parameters import GaitParameters
from naodyn.gait.patterns import PATTERNS
from naodyn.models import CHAIN_MODELS
from naodyn.sim.run import BATCH_CONTROLLERS, BATCH_INTEGRATORS
from naodyn.sim.settings import DT_RANGE, MAX_PERTURB, WalkSettings

#: The sampling methods.
METHODS = ("random", "latin", "grid")
#: The most walks one sweep may hold.
MAX_WALKS = 1_000_000
#: The largest seed (NumPy's legacy 32-bit seeds, as ``naodyn walk --seed``).
MAX_SEED = 2**32 - 1
#: The version of the spec format in the hash: a change of its meaning changes every hash.
FORMAT = "naodyn-sweep v1"


@dataclass(frozen=True)
class Parameter:
    """What a ``[vary]`` key may take: its unit (for the CSV header), its kind (``real``, ``integer`` or
    ``choice``), its range (``low``, ``high``, open at ``low`` if ``low_open``) or its choices."""

    unit: str
    kind: str = "real"
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    choices: tuple[str, ...] = ()

    def check(self, key: str, value: object) -> float | int | str:
        """``value`` as this parameter's type, in range; else the error naming ``key``."""
        if self.kind == "choice":
            return str(validation.choice(key, value, self.choices))
        if self.kind == "integer":
            return validation.integer(key, value, low=None if self.low is None else int(self.low))
        return validation.real(key, value, low=self.low, high=self.high, low_open=self.low_open, unit=self.unit)


_LENGTH = Parameter("m", low=-gait.gait_parameters.MAX_LENGTH, high=gait.gait_parameters.MAX_LENGTH)
_TIME = Parameter("s", low=0.0, high=gait.gait_parameters.MAX_T1, low_open=True)
_FACTOR_GAIN = Parameter("factor", low=0.0, high=100.0, low_open=True)

#: Every ``[vary]`` key. ``gait.*``: a field of :class:`~naodyn.gait.GaitParameters` (checked again per sample by
#: the gait); ``gains.*``: factors on K_p, K_v, K_i; ``model.mass``: a factor on every link's mass and rotational
#: inertia; ``model.com_*``: m added to every link's CoM (link frame); ``start.perturb``: rad.
PARAMETERS: dict[str, Parameter] = {
    **{
        f"gait.{f.name}": (
            Parameter("", kind="integer", low=1)
            if f.name == "steps"
            else Parameter("", kind="choice", choices=validation.SUPPORTS)
            if f.name == "first_support"
            else _TIME
            if f.name in ("T1", "T")
            else _LENGTH
        )
        for f in fields(GaitParameters)
    },
    "gains.kp": _FACTOR_GAIN,
    "gains.kv": _FACTOR_GAIN,
    "gains.ki": _FACTOR_GAIN,
    "model.mass": Parameter("factor", low=0.0, high=10.0, low_open=True),
    "model.com_x": Parameter("m", low=-0.1, high=0.1),
    "model.com_y": Parameter("m", low=-0.1, high=0.1),
    "model.com_z": Parameter("m", low=-0.1, high=0.1),
    "start.perturb": Parameter("rad", low=0.0, high=MAX_PERTURB),
}


@dataclass(frozen=True)
class Samples:
    """How to sample: ``method`` (:data:`METHODS`), ``count`` (random and latin; None for grid) and ``seed``."""

    method: str = "random"
    count: int | None = None
    seed: int = 0


@dataclass(frozen=True)
class Vary:
    """One varied parameter: its key (:data:`PARAMETERS`) and values — (low, high) for random and latin, the list
    of values for grid."""

    key: str
    values: tuple[Any, ...]

    @property
    def column(self) -> str:
        """The CSV header of the parameter, with its unit: ``gait.f_c [m]``."""
        unit = PARAMETERS[self.key].unit
        return f"{self.key} [{unit}]" if unit else self.key


@dataclass(frozen=True)
class Case:
    """One walk of a sweep: its sample index, one value per varied parameter (in the spec's order), and the seed
    of its initial perturbation."""

    index: int
    values: tuple[Any, ...]
    seed: int


@dataclass(frozen=True)
class Spec:
    """A checked sweep specification: the walk (``gait`` names it; ``params`` are its parameters, resolved where
    the spec was read so that a worker needs no gait file), the sampling and the varied parameters. Construction
    checks every field (:func:`check`)."""

    walk: WalkSettings
    params: GaitParameters
    samples: Samples
    vary: tuple[Vary, ...] = ()

    def __post_init__(self) -> None:
        check(self)

    @property
    def count(self) -> int:
        """The number of walks."""
        if self.samples.method == "grid":
            return math.prod(len(v.values) for v in self.vary)
        assert self.samples.count is not None  # checked
        return self.samples.count

    def as_dict(self) -> dict[str, Any]:
        """The spec as JSON-able data: the walk, the gait's resolved parameters, the sampling, the varied
        parameters in their order (as in ``sweep.json``)."""
        return {
            "format": FORMAT,
            "walk": asdict(self.walk),
            "gait_parameters": asdict(self.params),
            "samples": asdict(self.samples),
            "vary": [[v.key, list(v.values)] for v in self.vary],
        }

    @property
    def hash(self) -> str:
        """SHA-256 of :meth:`as_dict` as canonical JSON: equal hashes, equal walks."""
        text = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    def cases(self) -> list[Case]:
        """Every walk of the sweep, in sample-index order (:func:`sample`)."""
        return sample(self)


def check(spec: Spec) -> None:
    """Check every field of ``spec``; raise the error naming the first bad key, its value and the valid range."""
    w = spec.walk
    validation.choice("walk.model", w.model, CHAIN_MODELS)
    validation.choice("walk.controller (a sweep batches these)", w.controller, BATCH_CONTROLLERS)
    validation.choice("walk.integrator (a sweep batches these)", w.integrator, ("auto",) + BATCH_INTEGRATORS)
    validation.choice("walk.pattern", w.pattern, PATTERNS)
    validation.real("walk.dt", w.dt, low=DT_RANGE[0], high=DT_RANGE[1], unit="s")
    if w.steps is not None:
        validation.integer("walk.steps", w.steps, low=1)
    if not isinstance(w.saturate, bool):
        raise OutOfRange("walk.saturate", w.saturate, "true or false")
    validation.real("walk.perturb", w.perturb, low=0.0, high=MAX_PERTURB, unit="rad")
    validation.integer("walk.seed", w.seed, low=0, high=MAX_SEED)
    s = spec.samples
    validation.choice("samples.method", s.method, METHODS)
    validation.integer("samples.seed", s.seed, low=0, high=MAX_SEED)
    if s.method == "grid":
        if s.count is not None:
            raise OutOfRange("samples.count", s.count, "omitted for method grid (the walks: the product of the lists)")
    elif s.count is None:
        raise MissingParameter("key", "samples.count", [f"samples.count for method {s.method}"])
    else:
        validation.integer("samples.count", s.count, low=1, high=MAX_WALKS)
    keys = [v.key for v in spec.vary]
    for v in spec.vary:
        _check_vary(v, s.method)
        if keys.count(v.key) > 1:
            raise OutOfRange(f"vary.{v.key}", "given twice", "each key once")
    if "gains.ki" in keys and w.controller != "pid":
        raise OutOfRange("vary.gains.ki", w.controller, "walk.controller = 'pid' (the only controller with K_i)")
    if "gait.steps" in keys and w.steps is not None:
        raise OutOfRange("walk.steps", w.steps, "omitted when [vary] has gait.steps")
    if "start.perturb" in keys and w.perturb != 0.0:
        raise OutOfRange("walk.perturb", w.perturb, "omitted when [vary] has start.perturb")
    if s.method == "grid":
        total = validation.product(*(len(v.values) for v in spec.vary))
        if total > MAX_WALKS:
            raise OutOfRange("the [vary] grid", f"{total:g} walks", f"at most {MAX_WALKS:,} walks")


def _check_vary(v: Vary, method: str) -> None:
    """Check one ``[vary]`` entry for ``method``."""
    where = f"vary.{v.key}"
    validation.choice("[vary] key", v.key, PARAMETERS)
    p = PARAMETERS[v.key]
    if method == "grid":
        if not 1 <= len(v.values) <= MAX_WALKS:
            raise OutOfRange(where, list(v.values), f"a list of 1 to {MAX_WALKS:,} values for method grid")
        for i, x in enumerate(v.values):
            p.check(f"{where}[{i}]", x)
        return
    if p.kind == "choice":
        raise OutOfRange(where, list(v.values), f"a list of values of {list(p.choices)} with method grid")
    if len(v.values) != 2:
        raise OutOfRange(where, list(v.values), f"[low, high] for method {method}")
    low, high = (p.check(f"{where}[{i}]", x) for i, x in enumerate(v.values))
    if high < low:  # type: ignore[operator]  # both reals or both integers: checked
        raise OutOfRange(where, list(v.values), "[low, high] with low <= high")


def perturb_seed(seed: int, index: int) -> int:
    """The seed of sample ``index``'s initial perturbation: a 32-bit word of NumPy's SeedSequence of
    (``samples.seed``, index) — a function of the two alone, whatever chunk or machine runs the sample."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def unit_samples(method: str, count: int, dims: int, seed: int) -> np.ndarray:
    """``count`` × ``dims`` points in [0, 1): uniform (``random``) or a Latin hypercube (``latin``: column j puts
    one point in each stratum [k/count, (k+1)/count), at a uniform position within it, the strata in a random
    order), from NumPy's Generator seeded with ``seed``."""
    rng = np.random.default_rng(seed)
    if method == "random":
        return rng.random((count, dims))
    out = np.empty((count, dims))
    for j in range(dims):
        out[:, j] = (rng.permutation(count) + rng.random(count)) / count
    return out


def sample(spec: Spec) -> list[Case]:
    """The walks of ``spec``: the grid's product (first key slowest), or ``samples.count`` points of
    :func:`unit_samples` mapped onto each [low, high] (an integer parameter: each integer of [low, high] equally
    likely)."""
    s = spec.samples
    if s.method == "grid":
        rows: list[tuple[Any, ...]] = list(itertools.product(*(v.values for v in spec.vary)))
    else:
        u = unit_samples(s.method, spec.count, len(spec.vary), s.seed)
        columns: list[list[Any]] = []
        for j, v in enumerate(spec.vary):
            low, high = v.values
            if PARAMETERS[v.key].kind == "integer":
                columns.append([min(int(high), int(low) + int(x * (high - low + 1))) for x in u[:, j]])
            else:
                columns.append([float(low + x * (high - low)) for x in u[:, j]])
        rows = list(zip(*columns)) if columns else [()] * spec.count
    keys = [v.key for v in spec.vary]
    seeds = "start.perturb" in keys
    return [Case(i, tuple(row), perturb_seed(s.seed, i) if seeds else spec.walk.seed) for i, row in enumerate(rows)]


# ----------------------------------------------------------------------------------------------------------------
# Reading SPEC.toml
# ----------------------------------------------------------------------------------------------------------------

#: The keys of each table of a spec file.
_WALK_KEYS = tuple(f.name for f in fields(WalkSettings))
_SAMPLES_KEYS = tuple(f.name for f in fields(Samples))


def load(path: str | Path) -> Spec:
    """The checked spec of a TOML file (module docstring). A file that is not UTF-8 TOML, or a table of the wrong
    kind, raises :class:`~naodyn.errors.InvalidSweepSpec`; a bad key or value raises the error of its check
    (``OutOfRange``, ``InvalidChoice``, ``MissingParameter``); every message starts with the file's name."""
    path = Path(path)
    text = read_text(path, InvalidSweepSpec)
    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, ValueError, RecursionError) as exc:
        raise InvalidSweepSpec(f"{path}: not valid TOML ({exc})") from exc
    try:
        return parse(data, path.parent)
    except NaodynError as exc:
        exc.args = (f"{path}: {exc}",)  # the same error, naming the file
        raise


def _table(data: dict[str, Any], name: str, keys: tuple[str, ...]) -> dict[str, Any]:
    """The table ``name`` of the spec ({} when absent), its keys among ``keys``."""
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise InvalidSweepSpec(f"{name} = {table!r} is not a table; write {name} = {{ ... }} or [{name}]")
    for key in table:
        if key not in keys:
            raise InvalidChoice(f"{name} key", key, keys)
    return table


def parse(data: dict[str, Any], folder: Path = Path(".")) -> Spec:
    """The checked spec of a table — a spec file's contents, or the same as a dict — whose relative gait path is
    relative to ``folder``; the errors of :func:`load`, without the file's name."""
    if not isinstance(data, dict):
        raise InvalidSweepSpec(f"a sweep spec is a table of walk, samples and vary, not {type(data).__name__}")
    for key in data:
        validation.choice("table", key, ("walk", "samples", "vary"))
    walk = _table(data, "walk", _WALK_KEYS)
    samples = _table(data, "samples", _SAMPLES_KEYS)
    vary = _table(data, "vary", tuple(PARAMETERS))
    name = walk.get("gait", WalkSettings.gait)
    if not isinstance(name, str):
        raise OutOfRange("walk.gait", name, "table6.1, table7.1 or the path of a gait TOML file")
    found = folder / name if name.endswith(".toml") and not Path(name).is_absolute() else Path(name)
    try:
        params = gait.parameters(str(found))
    except InvalidChoice as exc:
        raise InvalidChoice("walk.gait", name, exc.choices) from exc
    real = {k: float(x) for k, x in walk.items() if k in ("dt", "perturb") and _is_int(x)}  # TOML's 0 for 0.0
    settings = replace(WalkSettings(), **{**walk, **real})
    entries = []
    for key, values in vary.items():
        if not isinstance(values, list):
            raise OutOfRange(f"vary.{key}", values, "a list: [low, high] for random and latin, the values for grid")
        p = PARAMETERS[key]
        entries.append(Vary(key, tuple(p.check(f"vary.{key}[{i}]", x) for i, x in enumerate(values))))
    return Spec(settings, params, Samples(**samples), tuple(entries))


def _is_int(x: object) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)
