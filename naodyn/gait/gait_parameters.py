"""The parameters of the cycloidal walk (reading R-3, docs/errata.md#R-3): :class:`GaitParameters` with the names of
Tables 6.1 and 7.1 in SI units, validated on construction; the thesis' two parameter sets :data:`TABLE_6_1` and
:data:`TABLE_7_1`; :func:`load_parameters` for TOML files and :func:`parameters` for a command line's ``--gait``.

Validation names the first bad parameter and its valid range: each value's own range, the lateral shift that keeps
the pelvis over the support sole (:func:`_validate_lateral`), and the legs' reach along the whole walk
(:func:`naodyn.gait.reach.validate_reach`).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from naodyn import validation
from naodyn.errors import InvalidChoice, InvalidGaitFile, MissingParameter, NaodynError, OutOfRange
from naodyn.fileio.files import read_text
from naodyn.formatting import number
from naodyn.gait.reach import validate_reach
from naodyn.gait.walking_pattern import start_kind
from naodyn.models import nao_h25, params


@dataclass(frozen=True)
class RawParameters:
    """The fields of :class:`GaitParameters` (see there) without validation: the validators evaluate variants of a
    parameter set (``dataclasses.replace`` of a RawParameters) without recursing into ``__post_init__``."""

    steps: int
    x_ci: float
    T1: float
    z_ci: float
    h_c: float
    y_ci: float
    f_c: float
    s: float
    h_p: float
    T: float | None = None
    first_support: str = "right"

    @property
    def v_c(self) -> float:
        """Pelvis forward speed of a full step, v_c = s/(2 T1) (m/s)."""
        return self.s / (2 * self.T1)

    @property
    def period(self) -> float:
        """Step period T (s): T1 when ``T`` is None."""
        return self.T1 if self.T is None else self.T

    @property
    def start(self) -> str:
        """``"behind"`` (x_ci = −s/4, free foot behind) or ``"together"`` (x_ci = 0, feet together)."""
        return start_kind(self)

    @property
    def duration(self) -> float:
        """Duration of the whole walk (s): (steps + 1) periods, the closing step included."""
        return (self.steps + 1) * self.period


@dataclass(frozen=True)
class GaitParameters(RawParameters):
    """Parameters of the cycloidal walk, the names of Tables 6.1/7.1 (SI units; the tables print mm and mm/s).

    Attributes:
        steps: n_A (Table 6.1) or n_s (Table 7.1): steps before the closing step that brings the feet together
            (an integer ≥ 1; an integral float such as ``4.0``, as TOML or JSON may give it, is stored as ``4``).
        x_ci: pelvis x relative to the support ankle at t = 0 (m): −s/4 (free foot behind, ch. 6) or 0 (feet
            together, ch. 7); any other value is rejected.
        T1: single-support time of one step (s). The tables give v_c instead: T1 = s/(2 v_c) (:attr:`v_c`).
        z_ci: pelvis height, point P above the ankles (m).
        h_c: amplitude of the pelvis' vertical bump (m), 0 in both tables.
        y_ci: pelvis lateral position at the start and end of every step (m, y left).
        f_c: peak lateral shift of the pelvis toward the support foot (m, ≥ 0; applied as −f_c for right support).
        s: step length (m): each free foot travels s; the support ankle advances s/2 per step.
        h_p: peak height of the free ankle (m).
        T: step period (s) ≥ T1; T − T1 is the double support. None: T = T1 (instantaneous double support).
        first_support: ``"right"`` (ch. 6 listing) or ``"left"`` (ch. 7).

    Every value is validated on construction (also by ``dataclasses.replace``); a bad one raises
    :class:`~naodyn.errors.OutOfRange` (or ``InvalidChoice``) naming it and its valid range.
    """

    def __post_init__(self) -> None:
        object.__setattr__(self, "steps", _validate(self._raw()).steps)

    def _raw(self) -> RawParameters:
        """The same values as an unvalidated :class:`RawParameters`."""
        return RawParameters(**{f.name: getattr(self, f.name) for f in fields(RawParameters)})


#: Range of the single-support time T1 (s) and the largest step period T: from the 1 ms playback grid of the exports
#: to 10^6 s (11.6 days per step), where the cycloidal laws (T1² in their accelerations) stay well inside floats.
MIN_T1, MAX_T1 = 1e-3, 1e6
_TIMES = "s (from 1 ms, the playback grid, to 10^6 s)"
#: Largest |length| (m) of a gait parameter before the reach checks: NAO's legs are about 0.2 m long.
MAX_LENGTH = 1.0
_LENGTHS = "m (NAO's legs are about 0.2 m long)"


def _validate(p: RawParameters) -> RawParameters:
    """Check every parameter; raise OutOfRange / InvalidChoice naming the first bad one and its valid range. Returns
    p with ``steps`` as an int."""
    p = replace(p, steps=validation.integer("steps", p.steps, low=1))
    validation.choice("first_support", p.first_support, validation.SUPPORTS)
    for name in ("x_ci", "T1", "z_ci", "h_c", "y_ci", "f_c", "s", "h_p", "T"):
        value = getattr(p, name)
        if value is None and name == "T":
            continue
        validation.real(name, value)
        if name not in ("T1", "T"):
            validation.real(name, value, low=-MAX_LENGTH, high=MAX_LENGTH, unit=_LENGTHS)
    validation.real("T1", p.T1, low=0, low_open=True, unit="s")
    validation.real("T1", p.T1, low=MIN_T1, high=MAX_T1, unit=_TIMES)
    if p.T is not None:
        validation.real("T", p.T, low=0, low_open=True, unit="s")
        if p.T < p.T1:
            raise OutOfRange("T", p.T, f">= T1 = {number(p.T1)} s (T1 > T: the single support cannot outlast the step)")
        validation.real("T", p.T, high=MAX_T1, unit=_TIMES)
    top = params.GEOMETRY.pelvis_height
    validation.real(
        "h_c", p.h_c, low=-top, high=top, unit="m (the pelvis cannot rise or sink by more than the legs' length)"
    )
    validation.real("s", p.s, low=0, unit="m")
    validation.real("h_p", p.h_p, low=0, unit="m")
    validation.real("f_c", p.f_c, low=0, unit="m (the shift toward the support foot)")
    if not (abs(p.x_ci) <= 1e-12 or abs(p.x_ci + p.s / 4) <= 1e-12):
        raise OutOfRange(
            "x_ci", p.x_ci, f"-s/4 = {number(-p.s / 4)} m (free foot behind, ch. 6) or 0 m (feet together, ch. 7)"
        )
    _validate_lateral(p)
    validate_reach(p)
    return p


def _validate_lateral(p: RawParameters) -> None:
    """At mid-step the pelvis point must be over the support sole (nao_h25 sole box, docs/sources.md#S-1c), for both
    supports: |y_ci| ≤ (inner + outer)/2 and d7 − inner + |y_ci| ≤ f_c ≤ d7 + outer − |y_ci|."""
    d7, inner, outer = params.GEOMETRY.d7, nao_h25.SOLE_INNER, nao_h25.SOLE_OUTER
    half = (inner + outer) / 2
    validation.real("y_ci", p.y_ci, low=-half, high=half, unit="m (both support soles must be reachable by f_c)")
    lo, hi = d7 - inner + abs(p.y_ci), d7 + outer - abs(p.y_ci)
    where = f"m for y_ci = {number(p.y_ci)} m: the pelvis must pass over the support sole at mid-step"
    validation.real("f_c", p.f_c, low=lo, high=hi, unit=where)


def load_parameters(path: str | Path) -> GaitParameters:
    """Gait parameters from a TOML file with the names of :class:`GaitParameters` (SI units).

    ``base = "table-6.1"`` or ``"table-7.1"`` starts from a table and the other keys override it; without ``base``
    every field except ``T`` and ``first_support`` is required. ``v_c`` (m/s, the tables' name) may replace ``T1``
    (T1 = s/(2 v_c)). Example::

        base = "table-6.1"
        f_c = 0.045
        T = 1.2          # 0.2 s of double support

    A file that cannot be read, is larger than :data:`MAX_GAIT_FILE` or is not UTF-8 TOML raises
    :class:`~naodyn.errors.InvalidGaitFile` (it is read by :func:`naodyn.fileio.files.read_text`); a bad key or value
    raises the error of :class:`GaitParameters` (``OutOfRange``, ``InvalidChoice``) with the file's name in front.
    """
    text = read_text(path, InvalidGaitFile, limit=MAX_GAIT_FILE, kind="gait file (a few lines of TOML)")
    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, ValueError, RecursionError) as exc:
        raise InvalidGaitFile(f"{path}: not valid TOML ({exc})") from exc
    try:
        return _parameters_of(data)
    except NaodynError as exc:
        exc.args = (f"{path}: {exc}",)  # the same error, naming the file
        raise


#: Largest gait file (bytes).
MAX_GAIT_FILE = 1 << 20


#: How a gait file can leave parameters out.
_BASE_HINT = '; or start from a table with base = "table-6.1" or "table-7.1" and give only what differs'


def _parameters_of(data: dict[str, Any]) -> GaitParameters:
    """The parameters of a parsed gait file (:func:`load_parameters`)."""
    names = [f.name for f in fields(GaitParameters)]
    for key in data:
        validation.choice("gait parameter", key, names + ["v_c", "base"])
    base = data.pop("base", None)
    if base is not None:
        validation.choice("base parameter set", base, TABLES)
    if "v_c" in data:
        if "T1" in data:
            raise OutOfRange("v_c", data["v_c"], "omitted when T1 is given (T1 = s/(2 v_c))")
        v_c = validation.real("v_c", data.pop("v_c"), low=0, low_open=True, unit="m/s")
        if "s" not in data and base is None:
            raise MissingParameter("gait parameter", "s", ["s (to turn v_c into T1 = s/(2 v_c))"], _BASE_HINT)
        s = validation.real("s", data["s"] if "s" in data else TABLES[base].s, low=0, unit="m")
        if s == 0:
            raise OutOfRange("v_c", v_c, "none for s = 0 m (T1 = s/(2 v_c) would be 0 s); give T1 instead")
        low, high = s / (2 * MAX_T1), s / (2 * MIN_T1)
        validation.real(
            "v_c", v_c, low=low, high=high, unit=f"m/s for s = {number(s)} m (T1 = s/(2 v_c) in [1 ms, 10^6 s])"
        )
        data["T1"] = s / (2 * v_c)
    if base is not None:
        return replace(TABLES[base], **data)
    required = [n for n in names if n not in ("T", "first_support")]
    missing = [n for n in required if n not in data]
    if missing:
        shown = ["T1 (or v_c)" if n == "T1" else n for n in required]
        raise MissingParameter("gait parameter", missing[0], shown, _BASE_HINT)
    return GaitParameters(**data)


MM = params.MM

#: Table 6.1 (simulation, chapter 6), read as follows (reading R-3, docs/errata.md#R-3):
#:
#: * n_A = 4 steps, free foot behind at the start (the listing's ``Xpiei = -s/2``), right support first (listing).
#: * "x_cs 15 mm" → x_ci = −15 mm = −s/4: the pelvis midway between the feet (the sign is lost in the OCR).
#: * "v_c 6 mm/s" would give T1 = s/(2 v_c) = 5 s, but the listing that produced the chapter's figures runs
#:   T1 = 1 (``Vc = s/(2*T1)`` = 30 mm/s), erratum E-20. naodyn follows the listing: **T1 = 1 s**; the printed
#:   speed is ``dataclasses.replace(TABLE_6_1, T1=5.0)`` (v_c = 6 mm/s).
#: * "z_cs 245 mm" → z_ci = 245 mm (listing ``Zci = 0.245``); h_c = 0.
#: * printed "h_ci 0" → y_ci = 0 (listing ``Yci = 0``).
#: * "J_c 1.40" → f_c = 40 mm (listing ``Ycf = ∓0.04``; "1." is OCR noise).
#: * s = 60 mm, h_p = 15 mm (listing ``s = 0.06``, ``hp = 0.015``).
TABLE_6_1 = GaitParameters(
    steps=4,
    x_ci=-15 * MM,
    T1=1.0,
    z_ci=245 * MM,
    h_c=0.0,
    y_ci=0.0,
    f_c=40 * MM,
    s=60 * MM,
    h_p=15 * MM,
    first_support="right",
)

#: Table 7.1 (the real NAO, chapter 7), read as follows (reading R-3, docs/errata.md#R-3):
#:
#: * n_s = 4 steps, feet together at the start (Fig. 7.1a, x_ci = 0), left support first (ch. 7).
#: * v_c = 1.5 mm/s with s = 60 mm → T1 = s/(2 v_c) = 20 s, which matches the 20 s per step of ch. 7.
#: * z_ci = 245 mm, "H_c" h_c = 0, y_ca → y_ci = 0.
#: * "J_c = 50" → f_c = 50 mm; h_p = 20 mm.
TABLE_7_1 = GaitParameters(
    steps=4,
    x_ci=0.0,
    T1=20.0,
    z_ci=245 * MM,
    h_c=0.0,
    y_ci=0.0,
    f_c=50 * MM,
    s=60 * MM,
    h_p=20 * MM,
    first_support="left",
)

#: Named parameter sets (the ``base`` key of a TOML file).
TABLES = {"table-6.1": TABLE_6_1, "table-7.1": TABLE_7_1}


def parameters(spec: str) -> GaitParameters:
    """The gait parameters a command line names: ``table6.1`` / ``table7.1`` (or ``table-6.1`` / ``table-7.1``), or
    the path of a TOML file (:func:`load_parameters`). Anything else raises InvalidChoice naming the choices."""
    named = {key.replace("-", ""): value for key, value in TABLES.items()} | TABLES
    if spec in named:
        return named[spec]
    if spec.endswith(".toml") and Path(spec).is_file():
        return load_parameters(spec)
    raise InvalidChoice("gait", spec, ["table6.1", "table7.1", "FILE.toml (an existing file)"])
