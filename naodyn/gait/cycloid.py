"""The cycloidal walking pattern of chapter 4 and the joint references it induces (digest §4, §5).

**The laws inside one step** (digest §4.1, after Pámanes & Núñez, refs. [47], [48]); t is the time since the step
began, T1 the single-support time, T ≥ T1 the step period (T − T1 double support, T = T1 by default: the thesis'
"instantaneous" double support):

* bump B(t) = 2t/T1 − sin(4πt/T1)/2π on (0, T1/2], 1 − [(2t − T1)/T1 − sin(4πt/T1)/2π] on (T1/2, T1], 0 after:
  rises 0 → 1 → 0 with zero velocity and acceleration at 0, T1/2 and T1 (:func:`bump`);
* ramp C(t) = t/T1 − sin(2πt/T1)/2π on [0, T1], 1 after: 0 → 1 with zero velocity and acceleration at both ends
  (:func:`ramp`);
* pelvis point P: x = x_ci + v_c·t (v_c = s/2T1; held at x_ci + s/2 after T1), y = y_ci + σ·f_c·B(t),
  z = z_ci + h_c·B(t), with σ = −1 for right and +1 for left support (f_c is the shift *toward* the support foot;
  y points left, erratum E-1);
* free ankle: x = −s/2 + s·C(t), y = its own lane (±d7), z = h_p·B(t).

Positions x are relative to the support ankle, as the listing's IK uses them; :class:`Pattern` gives world
positions (the support ankle advances by s/2 per step, the listing's ``Xfijo = j*S/2``). The velocities and
accelerations are the analytic derivatives of these laws — of the cycloid itself for the foot height, not the
listing's sine-arch ``Zpiep`` (erratum E-13); the listing's half-dependent signs in the pelvis laws are read as "+"
in both halves (E-18).

**The walk** (:func:`walk`): ``steps`` steps with alternating support from ``first_support``, then one closing step
that brings the feet together. The start is read from x_ci (the pelvis x relative to the support ankle at t = 0):

* x_ci = −s/4 — the free foot starts behind (chapter 6, Table 6.1): every step is the full step above; the closing
  step moves the free foot from −s/2 to 0 and decelerates the pelvis from v_c to rest over s/4
  (x = x0 + (s/4)(u + sin(πu)/π), u = t/T1);
* x_ci = 0 — the feet start together (chapter 7, Table 7.1): the first step moves the free foot from 0 to s/2 and
  accelerates the pelvis from rest to v_c over s/4 (x = (s/4)(u − sin(πu)/π)); then full steps, then the closing
  step.

Half steps keep T1, and their pelvis laws join the full steps with the same velocity (v_c) and zero acceleration,
so the Cartesian references are C¹ across every step switch (C² in fact). The walk from x_ci = −s/4 starts with the
pelvis already at v_c, exactly as the thesis' x = x_ci + v_c·t does. With T > T1 the thesis' pelvis law stops the
pelvis during double support (x held at x_ci + s/2), so its velocity jumps by v_c at t = T1 and at the next step's
start; the positions stay continuous.

**Parameters** (:class:`GaitParameters`): the names of Tables 6.1 and 7.1, SI units, validated on construction
(:data:`TABLE_6_1`, :data:`TABLE_7_1`, :func:`load_parameters` for TOML files).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from math import isfinite, pi, sqrt
from pathlib import Path
from typing import NamedTuple

import numpy as np

from naodyn import validation
from naodyn.errors import InvalidChoice, InvalidGaitFile, OutOfRange
from naodyn.kinematics import ik
from naodyn.models import CHAIN_MODELS, dh, nao_h25, params, to_naoqi_array

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

# --------------------------------------------------------------------------------------------------------------
# The cycloidal laws (digest §4.1)
# --------------------------------------------------------------------------------------------------------------


def bump(t: object, T1: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """B(t), B'(t), B''(t) of the cycloidal bump (digest §4.1): 0 → 1 → 0 over [0, T1], 0 outside.

    B = 2t/T1 − sin(4πt/T1)/2π (first half), 1 − [(2t − T1)/T1 − sin(4πt/T1)/2π] (second half);
    B' = ±(2/T1)(1 − cos(4πt/T1)), B'' = ±(8π/T1²) sin(4πt/T1) (+ first half, − second half). Units 1, 1/s, 1/s².
    """
    t = np.asarray(t, dtype=float)
    inside = (t > 0) & (t <= T1)
    first = t <= T1 / 2
    w = 4 * pi * t / T1
    rise = 2 * t / T1 - np.sin(w) / (2 * pi)
    b = np.where(first, rise, 2.0 - rise)
    sign = np.where(first, 1.0, -1.0)
    db = sign * (2 / T1) * (1 - np.cos(w))
    ddb = sign * (8 * pi / T1**2) * np.sin(w)
    return np.where(inside, b, 0.0), np.where(inside, db, 0.0), np.where(inside, ddb, 0.0)


def ramp(t: object, T1: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """C(t), C'(t), C''(t) of the cycloidal ramp (digest §4.1): 0 → 1 over [0, T1], 0 before, 1 after.

    C = t/T1 − sin(2πt/T1)/2π, C' = (1 − cos(2πt/T1))/T1, C'' = (2π/T1²) sin(2πt/T1). Units 1, 1/s, 1/s².
    """
    t = np.asarray(t, dtype=float)
    u = np.clip(t / T1, 0.0, 1.0)
    inside = (t > 0) & (t < T1)
    c = u - np.sin(2 * pi * u) / (2 * pi)
    dc = (1 - np.cos(2 * pi * u)) / T1
    ddc = (2 * pi / T1**2) * np.sin(2 * pi * u)
    return c, np.where(inside, dc, 0.0), np.where(inside, ddc, 0.0)


#: Pelvis advance laws s(u), s'(u), s''(u) of u = t/T1 ∈ [0, 1], normalised to s(1) = 1: the thesis' constant
#: velocity ("cruise"), and naodyn's cycloidal start from rest and stop to rest (half steps, module docstring).
_ADVANCE: dict[str, Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]] = {
    "cruise": lambda u: (u, np.ones_like(u), np.zeros_like(u)),
    "start": lambda u: (u - np.sin(pi * u) / pi, 1 - np.cos(pi * u), pi * np.sin(pi * u)),
    "stop": lambda u: (u + np.sin(pi * u) / pi, 1 + np.cos(pi * u), -pi * np.sin(pi * u)),
}


def advance(t: object, T1: float, distance: float, law: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pelvis forward advance over a step, its velocity and acceleration (m, m/s, m/s²).

    ``cruise``: distance·t/T1 (the thesis' v_c·t, v_c = distance/T1); ``start``: distance·(u − sin(πu)/π), from rest
    to 2·distance/T1; ``stop``: distance·(u + sin(πu)/π), from 2·distance/T1 to rest (u = t/T1). Held at
    ``distance`` with zero velocity after T1 (double support), 0 before 0.
    """
    validation.choice("pelvis advance law", law, _ADVANCE)
    t = np.asarray(t, dtype=float)
    inside = (t >= 0) & (t <= T1)
    u = np.clip(t / T1, 0.0, 1.0)
    x, dx, ddx = _ADVANCE[law](u)
    return distance * x, np.where(inside, distance * dx / T1, 0.0), np.where(inside, distance * ddx / T1**2, 0.0)


# --------------------------------------------------------------------------------------------------------------
# Parameters (Tables 6.1 and 7.1, digest §4.2)
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GaitParameters:
    """Parameters of the cycloidal walk, the names of Tables 6.1/7.1 (SI units; the tables print mm and mm/s).

    Attributes:
        steps: n_A (Table 6.1) or n_s (Table 7.1): steps before the closing step that brings the feet together.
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

    def __post_init__(self) -> None:
        _validate(self._spec())

    def _spec(self) -> _Spec:
        """The same values as an unvalidated :data:`_Spec`."""
        return _Spec(*(getattr(self, f.name) for f in fields(self)))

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
        return _start(self._spec())

    @property
    def duration(self) -> float:
        """Duration of the whole walk (s): (steps + 1) periods, the closing step included."""
        return (self.steps + 1) * self.period


#: GaitParameters' fields as a plain NamedTuple, without validation: the validators evaluate variants of a
#: parameter set (``_Spec._replace``) without recursing into ``__post_init__``.
_Spec = NamedTuple("_Spec", [(f.name, f.type) for f in fields(GaitParameters)])


def _start(p: _Spec) -> str:
    return "together" if abs(p.x_ci) <= 1e-12 else "behind"


def _leg_span(a: float, b: float) -> tuple[float, float]:
    """Hip–ankle distances (m) the walk may ask of a leg with links a, b: from the knee folded to NAO's largest
    KneePitch (2.1125 rad, nao-facts §3) to the knee bent by ik.MIN_KNEE (2°, the IK's near-singular bound)."""
    fold = min(nao_h25.JOINT_BY_NAME[n].upper for n in ("LKneePitch", "RKneePitch"))
    return sqrt(a * a + b * b + 2 * a * b * np.cos(fold)), sqrt(a * a + b * b + 2 * a * b * np.cos(ik.MIN_KNEE))


def _positive(name: str, value: float, unit: str) -> None:
    if not value > 0:
        raise OutOfRange(name, value, f"> 0 {unit}")


def _validate(p: _Spec) -> None:
    """Check every parameter; raise OutOfRange / InvalidChoice naming the first bad one and its valid range."""
    if isinstance(p.steps, bool) or not isinstance(p.steps, (int, np.integer)) or p.steps < 1:
        raise OutOfRange("steps", p.steps, "an integer >= 1")
    validation.choice("first_support", p.first_support, validation.SUPPORTS)
    for name in ("x_ci", "T1", "z_ci", "h_c", "y_ci", "f_c", "s", "h_p", "T"):
        value = getattr(p, name)
        if value is None and name == "T":
            continue
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float, np.floating, np.integer))
            or not isfinite(value)
        ):
            raise OutOfRange(name, value, "a finite real number")
    _positive("T1", p.T1, "s")
    if p.T is not None:
        _positive("T", p.T, "s")
        if p.T < p.T1:
            raise OutOfRange("T", p.T, f">= T1 = {p.T1!r} s (T1 > T: the single support cannot outlast the step)")
    if p.s < 0:
        raise OutOfRange("s", p.s, ">= 0 m")
    if p.h_p < 0:
        raise OutOfRange("h_p", p.h_p, ">= 0 m")
    if p.f_c < 0:
        raise OutOfRange("f_c", p.f_c, ">= 0 m (the shift toward the support foot)")
    if not (abs(p.x_ci) <= 1e-12 or abs(p.x_ci + p.s / 4) <= 1e-12):
        raise OutOfRange(
            "x_ci", p.x_ci, f"-s/4 = {-p.s / 4!r} m (free foot behind, ch. 6) or 0 m (feet together, ch. 7)"
        )
    _validate_lateral(p)
    _validate_reach(p)


def _validate_lateral(p: _Spec) -> None:
    """At mid-step the pelvis point must be over the support sole (nao_h25 sole box, S1c), for both supports."""
    d7, inner, outer = params.GEOMETRY.d7, nao_h25.SOLE_INNER, nao_h25.SOLE_OUTER
    half = (inner + outer) / 2
    if abs(p.y_ci) > half:
        raise OutOfRange("y_ci", p.y_ci, f"[{-half!r}, {half!r}] m (both support soles must be reachable by f_c)")
    lo, hi = d7 - inner + abs(p.y_ci), d7 + outer - abs(p.y_ci)
    if not lo <= p.f_c <= hi:
        raise OutOfRange(
            "f_c",
            p.f_c,
            f"[{lo:.6g}, {hi:.6g}] m for y_ci = {p.y_ci!r} m: the pelvis must pass over the support sole at mid-step",
        )


def _reach_excess(p: _Spec) -> float:
    """Largest distance (m) by which a leg's hip–ankle distance leaves its span anywhere in the walk (≤ 0: fine)."""
    pat = _evaluate(p, *_sample_grid(p, 81))
    excess = -np.inf
    g = params.GEOMETRY
    for side in validation.SUPPORTS:
        rows = pat.support == side
        if not rows.any():
            continue
        rest = dh.leg_chain(side).rest_frames()
        pelvis0 = dh.leg_chain(side).pelvis(np.zeros(dh.N_JOINTS))[:3, 3]
        hip_s, hip_f = rest[6][:3, 3] - pelvis0, rest[7][:3, 3] - pelvis0
        for hip, ankle, span in (
            (hip_s, pat.support_ankle[rows], _leg_span(g.d3, g.d4)),
            (hip_f, pat.foot[rows], _leg_span(g.d11, g.d10)),
        ):
            dist = np.linalg.norm(pat.pelvis[rows] + hip - ankle, axis=1)
            excess = max(excess, float(np.max(dist - span[1])), float(np.max(span[0] - dist)))
    return excess


def _bisect(ok: Callable[[float], bool], good: float, bad: float, iterations: int = 40) -> float:
    """The boundary between a value where ``ok`` holds and one where it does not (monotone ``ok``)."""
    for _ in range(iterations):
        mid = (good + bad) / 2
        good, bad = (mid, bad) if ok(mid) else (good, mid)
    return good


def _z_range(p: _Spec) -> tuple[float, float] | None:
    """The pelvis heights z_ci (m) at which the legs reach the pattern p (None: none does)."""
    ok = lambda z: _reach_excess(p._replace(z_ci=z)) <= 0  # noqa: E731
    top = params.GEOMETRY.pelvis_height
    z_ok = next((z for z in np.linspace(0.0, top, 254) if ok(z)), None)
    return None if z_ok is None else (_bisect(ok, z_ok, 0.0), _bisect(ok, z_ok, top))


def _validate_reach(p: _Spec) -> None:
    """The legs must reach the pattern (hip–ankle distances within :func:`_leg_span`). Checked in three stages that
    each add one parameter — the pelvis height standing (z_ci, with f_c and h_c), the foot lift (h_p), the step
    (s) — and the first stage that fails names its parameter with the valid range (found by bisection)."""
    standing = p._replace(s=0.0, x_ci=0.0, h_p=0.0)
    legs = "the legs' reach, knees bent between 2 deg and NAO's 2.11 rad"
    if _reach_excess(standing) > 0:
        z = _z_range(standing)
        if z is None:
            raise OutOfRange("f_c", p.f_c, f"smaller: no pelvis height z_ci reaches this shift ({legs})")
        raise OutOfRange(
            "z_ci", p.z_ci, f"[{z[0]:.6g}, {z[1]:.6g}] m for f_c = {p.f_c!r} m, h_c = {p.h_c!r} m ({legs})"
        )
    lifted = standing._replace(h_p=p.h_p)
    if _reach_excess(lifted) > 0:
        h_hi = _bisect(lambda h: _reach_excess(lifted._replace(h_p=h)) <= 0, 0.0, p.h_p)
        raise OutOfRange("h_p", p.h_p, f"[0, {h_hi:.6g}] m at z_ci = {p.z_ci!r} m ({legs})")
    if _reach_excess(p) > 0:
        x_of = (lambda s: -s / 4) if _start(p) == "behind" else (lambda s: 0.0)
        s_hi = _bisect(lambda s: _reach_excess(p._replace(s=s, x_ci=x_of(s))) <= 0, 0.0, p.s)
        z = _z_range(p)
        other = "" if z is None else f"; or keep s and take z_ci in [{z[0]:.6g}, {z[1]:.6g}] m"
        raise OutOfRange("s", p.s, f"[0, {s_hi:.6g}] m at z_ci = {p.z_ci!r} m{other} ({legs})")


def load_parameters(path: str | Path) -> GaitParameters:
    """Gait parameters from a TOML file with the names of :class:`GaitParameters` (SI units).

    ``base = "table-6.1"`` or ``"table-7.1"`` starts from a table and the other keys override it; without ``base``
    every field except ``T`` and ``first_support`` is required. ``v_c`` (m/s, the tables' name) may replace ``T1``
    (T1 = s/(2 v_c)). Example::

        base = "table-6.1"
        f_c = 0.045
        T = 1.2          # 0.2 s of double support
    """
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as exc:
        raise InvalidGaitFile(f"{path}: cannot read the gait file ({exc.strerror or exc})") from exc
    except tomllib.TOMLDecodeError as exc:
        raise InvalidGaitFile(f"{path}: not valid TOML ({exc})") from exc
    names = [f.name for f in fields(GaitParameters)]
    for key in data:
        validation.choice("gait parameter", key, names + ["v_c", "base"])
    base = data.pop("base", None)
    if base is not None:
        validation.choice("base parameter set", base, TABLES)
    if "v_c" in data:
        if "T1" in data:
            raise OutOfRange("v_c", data["v_c"], "omitted when T1 is given (T1 = s/(2 v_c))")
        v_c = data.pop("v_c")
        if isinstance(v_c, bool) or not isinstance(v_c, (int, float)) or not (isfinite(v_c) and v_c > 0):
            raise OutOfRange("v_c", v_c, "a finite speed > 0 m/s")
        s = data.get("s", TABLES[base].s if base in TABLES else None)
        if s is None:
            raise InvalidChoice("missing gait parameter", "s", names)
        data["T1"] = s / (2 * v_c)
    if base is not None:
        return replace(TABLES[base], **data)
    missing = [n for n in names if n not in data and n not in ("T", "first_support")]
    if missing:
        raise InvalidChoice("missing gait parameter", missing[0], names)
    return GaitParameters(**data)


# --------------------------------------------------------------------------------------------------------------
# The walk: steps and the Cartesian pattern
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Step:
    """One support phase: index k, support side, start time t0 (s), world x of the support ankle (m), the pelvis
    advance (start x relative to the support ankle, distance, law of :func:`advance`) and the free-ankle swing
    (start x relative to the support ankle, distance)."""

    index: int
    support: str
    t0: float
    support_x: float
    pelvis_x0: float
    pelvis_dx: float
    pelvis_law: str
    foot_x0: float
    foot_dx: float


def _steps(p: _Spec) -> tuple[Step, ...]:
    other = {"right": "left", "left": "right"}
    period = p.T1 if p.T is None else p.T
    side, out = p.first_support, []
    s = p.s
    for k in range(p.steps + 1):
        if k == p.steps:  # closing step: free foot from behind to alongside, pelvis decelerates to rest
            laws = (-s / 4, s / 4, "stop", -s / 2, s / 2)
        elif k == 0 and _start(p) == "together":  # opening half step from the feet together
            laws = (0.0, s / 4, "start", 0.0, s / 2)
        else:
            laws = (-s / 4, s / 2, "cruise", -s / 2, s)
        out.append(Step(k, side, k * period, k * s / 2, *laws))
        side = other[side]
    return tuple(out)


def walk(p: GaitParameters) -> tuple[Step, ...]:
    """The steps of the walk: ``p.steps`` steps, then the closing step (see the module docstring)."""
    return _steps(p)


@dataclass(frozen=True, eq=False)
class Pattern:
    """Cartesian references, world frame M (m, m/s, m/s²), one row per sample.

    ``step`` is the step index and ``support`` the support side of each sample; ``support_ankle`` the support
    ankle's world position; ``pelvis*`` the pelvis point P; ``foot*`` the free ankle. The pelvis is upright and the
    free foot flat throughout (pure translation, chapter 4).
    """

    t: np.ndarray
    step: np.ndarray
    support: np.ndarray
    support_ankle: np.ndarray
    pelvis: np.ndarray
    pelvis_velocity: np.ndarray
    pelvis_acceleration: np.ndarray
    foot: np.ndarray
    foot_velocity: np.ndarray
    foot_acceleration: np.ndarray


def _sample_grid(p: _Spec, per_step: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    period = p.T1 if p.T is None else p.T
    local = np.linspace(0.0, period, per_step)
    k = np.repeat(np.arange(p.steps + 1), per_step)
    tau = np.tile(local, p.steps + 1)
    return k * period + tau, k, tau


def _evaluate(p: _Spec, t: np.ndarray, k: np.ndarray, tau: np.ndarray) -> Pattern:
    """The pattern at times t, sample i in step k[i] at local time tau[i] (vectorised over samples)."""
    steps = _steps(p)
    d7 = params.GEOMETRY.d7
    n = len(t)
    support = np.array([steps[i].support for i in range(len(steps))])[k]
    sigma = np.where(support == "right", -1.0, 1.0)
    sx = np.array([st.support_x for st in steps])[k]
    b, db, ddb = bump(tau, p.T1)
    c, dc, ddc = ramp(tau, p.T1)
    px = np.empty((3, n))
    for law in _ADVANCE:
        rows = np.array([st.pelvis_law == law for st in steps])[k]
        if rows.any():
            dist = np.array([st.pelvis_dx for st in steps])[k][rows]
            x, dx, ddx = advance(tau[rows], p.T1, 1.0, law)
            px[:, rows] = dist * np.stack([x, dx, ddx])
    px[0] += sx + np.array([st.pelvis_x0 for st in steps])[k]
    fx0 = sx + np.array([st.foot_x0 for st in steps])[k]
    fdx = np.array([st.foot_dx for st in steps])[k]

    def stack(*cols: np.ndarray) -> np.ndarray:
        return np.stack([np.broadcast_to(col, (n,)) for col in cols], axis=1).astype(float)

    zeros = np.zeros(n)
    return Pattern(
        t=np.asarray(t, dtype=float),
        step=np.asarray(k),
        support=support,
        support_ankle=stack(sx, sigma * d7, zeros),
        pelvis=stack(px[0], p.y_ci + sigma * p.f_c * b, p.z_ci + p.h_c * b),
        pelvis_velocity=stack(px[1], sigma * p.f_c * db, p.h_c * db),
        pelvis_acceleration=stack(px[2], sigma * p.f_c * ddb, p.h_c * ddb),
        foot=stack(fx0 + fdx * c, -sigma * d7, p.h_p * b),
        foot_velocity=stack(fdx * dc, zeros, p.h_p * db),
        foot_acceleration=stack(fdx * ddc, zeros, p.h_p * ddb),
    )


def pattern(p: GaitParameters, t: object) -> Pattern:
    """The Cartesian pattern of the walk at times t (s, within [0, duration]); a sample at an exact step switch
    belongs to the step that begins there (the last instant of the walk to the closing step)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    bad = np.flatnonzero(~np.isfinite(t) | (t < 0) | (t > p.duration * (1 + 1e-12)))
    if bad.size:
        raise OutOfRange("t", float(t[bad[0]]), f"[0, {p.duration!r}] s (the walk's duration)")
    period = p.period
    k = np.minimum(np.floor(t / period + 1e-9).astype(int), p.steps)
    return _evaluate(p, t, k, np.clip(t - k * period, 0.0, period))


def step_pattern(p: GaitParameters, step: int, tau: object) -> Pattern:
    """The pattern of one step at local times tau ∈ [0, T] (s) — e.g. both sides of a step switch."""
    validation.choice("step", step, range(p.steps + 1))
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    bad = np.flatnonzero(~np.isfinite(tau) | (tau < 0) | (tau > p.period))
    if bad.size:
        raise OutOfRange("tau", float(tau[bad[0]]), f"[0, {p.period!r}] s (one step)")
    k = np.full(len(tau), step)
    return _evaluate(p, step * p.period + tau, k, tau)


# --------------------------------------------------------------------------------------------------------------
# The parameter sets of the thesis
# --------------------------------------------------------------------------------------------------------------

MM = params.MM

#: Table 6.1 (simulation, chapter 6), read as follows (digest §4.2):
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

#: Table 7.1 (the real NAO, chapter 7), read as follows (digest §4.2):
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


# --------------------------------------------------------------------------------------------------------------
# Joint references (IK + velocity model)
# --------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class References(Pattern):
    """The pattern with its joint references (read-only arrays, one row per sample).

    ``q_ref`` (rad), ``v_ref`` (rad/s), ``a_ref`` (rad/s²): θ1 … θ12 in thesis order, each row in the chain of
    that sample's support (``support``); ``q_naoqi`` (rad): the same positions by NAOqi name, columns
    ``naoqi_names`` (the order of :data:`naodyn.models.nao_h25.LEG_JOINTS`), through each sample's sign map.
    ``model`` names the Pinocchio model they were computed with.
    """

    q_ref: np.ndarray
    v_ref: np.ndarray
    a_ref: np.ndarray
    naoqi_names: tuple[str, ...]
    q_naoqi: np.ndarray
    model: str

    def naoqi(self, name: str) -> np.ndarray:
        """The reference of one NAOqi joint (rad) over time."""
        validation.choice("NAOqi joint", name, self.naoqi_names)
        return self.q_naoqi[:, self.naoqi_names.index(name)]

    @property
    def switches(self) -> np.ndarray:
        """Indices of the first sample of every step after the first."""
        return np.flatnonzero(np.diff(self.step)) + 1


def joint_references(pat: Pattern, model: str = "thesis-legs") -> References:
    """IK positions, velocities and accelerations of a pattern (eqs. 3.11–3.14), with Pinocchio's Jacobians.

    θ per sample by the vectorised closed form of :func:`naodyn.kinematics.ik.closed_form` (checked against Pinocchio's FK
    and Newton-refined where it misses by more than ik.TOLERANCE); θ̇ = J⁻¹ẋ, θ̈ = J⁻¹(ẍ − J̇θ̇) with
    ẋ_pel = (ṗ_P, 0) and ẋ_pie/pel = (R_Pᵀ(ṗ_F − ṗ_P), 0) (pure translation, digest §5.2).
    """
    n = len(pat.t)
    q, v, a = np.empty((n, 12)), np.empty((n, 12)), np.empty((n, 12))
    for side in validation.SUPPORTS:
        rows = np.flatnonzero(pat.support == side)
        if rows.size:
            q[rows], v[rows], a[rows] = _leg_references(pat, rows, side, model)
    refs = References(
        **{f.name: getattr(pat, f.name) for f in fields(Pattern)},
        q_ref=q,
        v_ref=v,
        a_ref=a,
        naoqi_names=nao_h25.LEG_JOINTS,
        q_naoqi=to_naoqi_array(q, pat.support),
        model=model,
    )
    for f in fields(refs):
        value = getattr(refs, f.name)
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
    return refs


def _leg_references(pat: Pattern, rows: np.ndarray, side: str, model: str) -> tuple[np.ndarray, ...]:
    rob = ik.robot(model, side)
    m, d = rob.model, rob.data
    frames = ik.operational_frames(m)
    pa, pl = ik.targets(side, pat.pelvis[rows], pat.foot[rows], support_ankle=pat.support_ankle[rows])
    q = ik.closed_form(pa, pl, side)
    r_p = ik.upright_pelvis(side)
    n = len(rows)
    x_pa, x_pl = np.zeros((n, 6)), np.zeros((n, 6))
    x_pa[:, :3] = pat.pelvis_velocity[rows]
    x_pl[:, :3] = (pat.foot_velocity[rows] - pat.pelvis_velocity[rows]) @ r_p
    xx_pa, xx_pl = np.zeros((n, 6)), np.zeros((n, 6))
    xx_pa[:, :3] = pat.pelvis_acceleration[rows]
    xx_pl[:, :3] = (pat.foot_acceleration[rows] - pat.pelvis_acceleration[rows]) @ r_p
    j_pa, j_pl = np.empty((n, 6, 6)), np.empty((n, 6, 6))
    reached = np.empty((n, 2, 4, 4))
    for i in range(n):
        j_pa[i], j_pl[i], _ = ik.jacobians(m, d, frames, q[i])
        reached[i, 0], reached[i, 1] = d.oMf[frames.pelvis].homogeneous, d.oMf[frames.foot].homogeneous
    base = d.oMf[frames.support].homogeneous
    wanted = np.stack([base @ pa, base @ pa @ pl], axis=1)
    for i in np.flatnonzero(np.abs(reached - wanted).max(axis=(1, 2, 3)) > ik.TOLERANCE):
        q[i] = ik.refine(rob, q[i], pa[i], pl[i])
        j_pa[i], j_pl[i], _ = ik.jacobians(m, d, frames, q[i])
    v = np.concatenate(
        [np.linalg.solve(j_pa, x_pa[..., None])[..., 0], np.linalg.solve(j_pl, x_pl[..., None])[..., 0]], axis=1
    )
    drift = np.empty((n, 12))
    for i in range(n):
        drift[i] = ik.drifts(m, d, frames, q[i], v[i], r_p)
    rhs_pa, rhs_pl = xx_pa - drift[:, :6], xx_pl - drift[:, 6:]
    a = np.concatenate(
        [np.linalg.solve(j_pa, rhs_pa[..., None])[..., 0], np.linalg.solve(j_pl, rhs_pl[..., None])[..., 0]], axis=1
    )
    return q, v, a


def references(p: GaitParameters, dt: float, model: str = "thesis-legs") -> References:
    """Joint references of the whole walk sampled every ``dt`` seconds from 0 to the walk's duration.

    Args:
        p: gait parameters (:data:`TABLE_6_1`, :data:`TABLE_7_1`, :func:`load_parameters`).
        dt: sampling period (s), > 0 and at most the step period.
        model: Pinocchio model for the Jacobians (``thesis-legs`` or ``nao-h25-legs``: same kinematics).
    """
    if isinstance(dt, bool) or not (isinstance(dt, (int, float)) and isfinite(dt) and 0 < dt <= p.period):
        raise OutOfRange("dt", dt, f"(0, {p.period!r}] s")
    validation.choice("model", model, CHAIN_MODELS)
    count = int(np.floor(p.duration / dt + 1e-9)) + 1
    return joint_references(pattern(p, np.arange(count) * dt), model)


def limit_report(refs: References) -> list[ik.LimitExcursion]:
    """NAO joint-limit excursions (positions and velocities) of references, see :func:`naodyn.kinematics.ik.limit_excursions`."""
    return ik.limit_excursions(refs.t, refs.q_ref, refs.support, refs.v_ref, model=refs.model)


__all__ = [
    "GaitParameters",
    "Pattern",
    "References",
    "Step",
    "TABLES",
    "TABLE_6_1",
    "TABLE_7_1",
    "advance",
    "bump",
    "joint_references",
    "limit_report",
    "load_parameters",
    "pattern",
    "ramp",
    "references",
    "step_pattern",
    "walk",
]
