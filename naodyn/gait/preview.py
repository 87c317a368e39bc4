"""A dynamically balanced pelvis pattern: Kajita et al. (2003) ZMP preview control on the linear inverted pendulum.

Kajita, Kanehiro, Kaneko, Fujiwara, Harada, Yokoi, Hirukawa, "Biped walking pattern generation by using preview
control of zero-moment point", ICRA 2003. The CoM moves at constant height z_c (the cart-table model); per axis
the state x = (c, ċ, c̈) is driven by the jerk u, sampled every ``dt_p``:

    x⁺ = A x + B u,  A = [[1, Δ, Δ²/2], [0, 1, Δ], [0, 0, 1]],  B = (Δ³/6, Δ²/2, Δ),  p = C x = c − (z_c/g) c̈,

and the jerk minimises Σ Q (p_ref − p)² + R Δu² with the reference previewed N = horizon/Δ samples ahead (the
integral-action form of Katayama et al. that Kajita uses). With P the solution of the discrete algebraic Riccati
equation (``scipy.linalg.solve_discrete_are``) of the augmented system (e, Δx), e = p − p_ref:

    u_k = −G_I Σᵢ e_i − G_x x_k − Σ_{j=1..N} G_p(j) p_ref(k + j).

**Footsteps** are the cycloidal walk's (:func:`naodyn.gait.walk`): same support sequence, support ankles, step
length and free-ankle cycloid of duration T1. Two changes make the walk feasible for *any* pattern, not only this
one: (i) a double support of ``double_support`` seconds after each swing (the ZMP cannot jump from one sole to the
other, and the soles' inner edges are 24 mm apart, docs/sources.md#S-1c), and (ii) a ``prologue`` of double support
before the first swing and an ``epilogue`` after the last (from rest, the CoM at mid-feet, a single support on one
sole at t = 0 is unbalanced whatever the pelvis does). The ZMP reference sits below the support ankle in single
support (:func:`sole_centre`: 38 mm from the nearest edge of the sole) and moves between soles
along the cycloidal ramp in double support; it starts and ends midway between the two sole centres.

**Pelvis from the CoM.** The pelvis point P = c − δ, δ = CoM − P of the model's masses in the walk's initial
posture (constant: the legs' motion changes δ by a few mm, which the multi-body simulation then measures); P's
height is z_ci − crouch, so z_c = z_ci − crouch + δ_z + FootHeight above the ground. The pattern is sampled at the
walk's ``dt`` by the exact piecewise-cubic CoM of the constant-jerk samples.

Defaults (:class:`PreviewSettings`): Δ = 10 ms, horizon 1.6 s, Q = 1, R = 1e-6 (m⁻², Kajita's values are
Δ = 5 ms, 1.6 s, Q = 1, R = 1e-6 on HRP-2P), double support 0.2 s, prologue 2 s, epilogue 1 s, crouch 10 mm. On
Table 6.1's footsteps the LIPM ZMP then tracks its reference within 1.7 mm (x 0.5 mm, y 1.7 mm;
tests/test_balance.py bounds it by 5 mm).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import pinocchio as pin
from scipy.linalg import solve_discrete_are

from naodyn import gait, kinematics, validation
from naodyn.errors import OutOfRange
from naodyn.models import CHAIN_MODELS, load, nao_h25
from naodyn.models.params import GEOMETRY, GRAVITY


@dataclass(frozen=True)
class PreviewSettings:
    """Preview-control parameters: sampling Δ (s), preview horizon (s), weights Q on the ZMP error (1/m²) and R on
    the jerk increment (s⁶/m²), double support per step, prologue and epilogue (s), and ``crouch`` (m): how much
    lower than z_ci the pelvis walks — the balanced pelvis swings ~50 mm sideways (Table 6.1's f_c is 40 mm), which
    at z_ci = 245 mm asks the legs for more than their 202.9 mm reach; 10 mm lower leaves them room. All validated."""

    dt: float = 0.01
    horizon: float = 1.6
    q: float = 1.0
    r: float = 1e-6
    double_support: float = 0.2
    prologue: float = 2.0
    epilogue: float = 1.0
    crouch: float = 0.01

    def __post_init__(self) -> None:
        checks = {
            "dt": (1e-3, 0.05),
            "horizon": (0.2, 5.0),
            "q": (1e-9, 1e9),
            "r": (1e-12, 1e3),
            "double_support": (0.05, 5.0),
            "prologue": (0.2, 10.0),
            "epilogue": (0.2, 10.0),
            "crouch": (0.0, 0.1),
        }
        for name, (lo, hi) in checks.items():
            validation.real(name, getattr(self, name), low=lo, high=hi)
        validation.real("horizon", self.horizon, low=10 * self.dt, unit=f"s (10 samples of dt = {self.dt:g} s)")


@dataclass(frozen=True)
class Gains:
    """Preview gains of one cart-table: integral G_I, state G_x (3), preview G_p(1 … N); A, B, C of the model."""

    integral: float
    state: np.ndarray
    preview: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray


def gains(z_c: float, settings: PreviewSettings = PreviewSettings()) -> Gains:
    """Kajita's preview gains for CoM height ``z_c`` (m) from the DARE of the augmented system
    x̃ = (e, Δx): Ã = [[1, CA], [0, A]], B̃ = (CB, B), Q̃ = diag(Q, 0, 0, 0)."""
    validation.real("CoM height z_c", z_c, low=0.05, high=2.0, unit="m")
    h = settings.dt
    a = np.array([[1.0, h, h * h / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
    b = np.array([[h**3 / 6], [h * h / 2], [h]])
    c = np.array([[1.0, 0.0, -z_c / GRAVITY]])
    at = np.block([[np.eye(1), c @ a], [np.zeros((3, 1)), a]])
    bt = np.vstack([c @ b, b])
    qt = np.zeros((4, 4))
    qt[0, 0] = settings.q
    p = solve_discrete_are(at, bt, qt, np.array([[settings.r]]))
    s = settings.r + (bt.T @ p @ bt).item()
    k = (bt.T @ p @ at) / s
    closed = at - bt @ k
    x = -closed.T @ p @ np.array([[1.0], [0.0], [0.0], [0.0]])
    n = int(round(settings.horizon / h))
    gp = np.empty(n)
    gp[0] = -k[0, 0]
    for j in range(1, n):
        gp[j] = (bt.T @ x).item() / s
        x = closed.T @ x
    return Gains(float(k[0, 0]), k[0, 1:].copy(), gp, a, b.ravel(), c.ravel())


def track(
    p_ref: np.ndarray, z_c: float, settings: PreviewSettings = PreviewSettings(), x0: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the preview controller on ZMP references (K, d) sampled every Δ (each column one axis; the last value
    is held beyond the end). Returns the states (K, 3, d) = (c, ċ, c̈), the jerks (K, d) and the LIPM ZMP
    p = c − (z_c/g) c̈ (K, d). ``x0`` (3, d): initial state, default the CoM at rest above p_ref[0]."""
    g = gains(z_c, settings)
    p_ref = np.atleast_2d(np.asarray(p_ref, dtype=float).T).T
    k_n, n = p_ref.shape[0], g.preview.size
    padded = np.vstack([p_ref, np.repeat(p_ref[-1:], n, axis=0)])
    x = np.zeros((3, p_ref.shape[1])) if x0 is None else np.array(x0, dtype=float)
    if x0 is None:
        x[0] = p_ref[0]
    states, jerks, zmp = np.empty((k_n, 3, p_ref.shape[1])), np.empty((k_n, p_ref.shape[1])), np.empty_like(p_ref)
    integral = np.zeros(p_ref.shape[1])
    for k in range(k_n):
        states[k], zmp[k] = x, g.C @ x
        integral += zmp[k] - p_ref[k]
        u = -g.integral * integral - g.state @ x - g.preview @ padded[k + 1 : k + 1 + n]
        jerks[k] = u
        x = g.A @ x + np.outer(g.B, u)
    return states, jerks, zmp


def sole_centre(side: str) -> np.ndarray:
    """The ZMP reference point of a support sole relative to its ankle, foot axes (m): the ankle's own ground point.

    Its margin to the sole rectangle (docs/sources.md#S-1c) is 38 mm (the inner edge). The rectangle's centre, 6 mm
    further out, would give 44 mm, but the CoM then follows it so far out that the support leg needs more than
    its 202.9 mm hip–ankle reach at z_ci = 245 mm (checked: IK fails by 0.3 mm in step 0 of Table 6.1)."""
    validation.support(side)
    return np.zeros(2)


@dataclass(frozen=True, eq=False)
class PreviewPattern:
    """The balanced pattern: the Cartesian :class:`naodyn.gait.Pattern` plus the ZMP reference and LIPM ZMP (N, 2),
    world (m), the CoM (N, 3) and its height z_c (m), the CoM–pelvis offset δ (m) and the settings."""

    pattern: gait.Pattern
    zmp_ref: np.ndarray
    zmp_lipm: np.ndarray
    com: np.ndarray
    z_c: float
    offset: np.ndarray
    settings: PreviewSettings


def com_offset(params: gait.GaitParameters, model: str) -> np.ndarray:
    """δ = CoM − P (m, world axes) of a chain model's masses (``thesis-legs`` or ``nao-h25-legs``, the latter the
    whole NAO's masses) in the walk's first posture (``pin.centerOfMass`` and the chain's pelvis frame)."""
    validation.choice("model", model, CHAIN_MODELS)
    first = gait.step_pattern(params, 0, [0.0])
    side = str(first.support[0])
    rob = load(model, side)
    pa, pl = kinematics.targets(side, first.pelvis, first.foot, support_ankle=first.support_ankle)
    theta = kinematics.closed_form(pa, pl, side)[0]
    data = rob.model.createData()
    com = pin.centerOfMass(rob.model, data, theta)
    pin.framesForwardKinematics(rob.model, data, theta)
    frames = kinematics.operational_frames(rob.model)
    return com - data.oMf[frames.pelvis].translation


def pattern(
    params: gait.GaitParameters, dt: float, model: str = "thesis-legs", settings: PreviewSettings = PreviewSettings()
) -> PreviewPattern:
    """The preview-control walk on the footsteps of ``params`` sampled every ``dt`` (s); see the module docstring.
    ``params.h_c`` must be 0 (the LIPM keeps the CoM height) and ``params.T`` None (the double support is
    ``settings.double_support``)."""
    if params.h_c != 0.0:
        raise OutOfRange("h_c", params.h_c, "0 (the linear inverted pendulum keeps the CoM height constant)")
    if params.T is not None:
        raise OutOfRange("T", params.T, "None (the preview walk sets its own double support)")
    validation.real("dt", dt, low=1e-4, high=settings.dt, unit="s (at most the preview sampling)")
    offset = com_offset(params, model)
    height = params.z_ci - settings.crouch
    z_c = height + offset[2] + nao_h25.FOOT_HEIGHT
    period = params.T1 + settings.double_support
    steps = gait.walk(params)
    duration = settings.prologue + len(steps) * period + settings.epilogue
    count = validation.sample_budget(
        f"the preview references ({duration:g} s every {dt:g} s)",
        validation.sample_count(duration, dt),
        gait.leg_references.BYTES_PER_SAMPLE,
    )
    t = np.arange(count) * dt
    local = t - settings.prologue
    k = np.clip(np.floor(local / period + 1e-9).astype(int), 0, len(steps) - 1)
    tau = np.where(local < 0, 0.0, local - k * period)  # time in the step; the epilogue extends the last one
    swing = np.minimum(tau, params.T1)
    cyc = _cycloidal_rows(params, k, swing)
    moving = (local >= 0) & (tau < params.T1)
    foot_v = np.where(moving[:, None], cyc.foot_velocity, 0.0)
    foot_a = np.where(moving[:, None], cyc.foot_acceleration, 0.0)

    grid = np.arange(int(np.ceil(duration / settings.dt)) + 1) * settings.dt
    p_ref = zmp_reference(params, settings, grid)
    states, _, zmp = track(p_ref, z_c, settings)
    com, dcom, ddcom = _sample(states, settings.dt, t)
    pelvis = np.c_[com - offset[:2], np.full(len(t), height)]
    zeros = np.zeros((len(t), 1))
    pat = gait.Pattern(
        t=t,
        step=k,
        support=cyc.support,
        support_ankle=cyc.support_ankle,
        pelvis=pelvis,
        pelvis_velocity=np.c_[dcom, zeros],
        pelvis_acceleration=np.c_[ddcom, zeros],
        foot=cyc.foot,
        foot_velocity=foot_v,
        foot_acceleration=foot_a,
    )
    lipm = np.array([np.interp(t, grid, zmp[:, i]) for i in range(2)]).T
    ref = zmp_reference(params, settings, t)
    return PreviewPattern(pat, ref, lipm, np.c_[com, np.full(len(t), z_c - nao_h25.FOOT_HEIGHT)], z_c, offset, settings)


def _cycloidal_rows(params: gait.GaitParameters, k: np.ndarray, swing: np.ndarray) -> gait.Pattern:
    """The cycloidal pattern (foot, supports) of step k[i] at swing time swing[i] ∈ [0, T1]."""
    rows = [gait.step_pattern(params, int(step), swing[k == step]) for step in np.unique(k)]
    order = np.concatenate([np.flatnonzero(k == step) for step in np.unique(k)])
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    merged = {f.name: np.concatenate([getattr(r, f.name) for r in rows])[inverse] for f in fields(gait.Pattern)}
    return gait.Pattern(**merged)


def zmp_reference(params: gait.GaitParameters, settings: PreviewSettings, t: np.ndarray) -> np.ndarray:
    """The ZMP reference (N, 2), world (m), at times t: held at mid-feet for the first half of the prologue (the
    pendulum must start from rest: the preview spreads its initial counter-move over that time), then along the
    cycloidal ramp C(t) to the first support point, held there in single support, ramped between support points in
    each double support, and back to mid-feet over the first half of the epilogue."""
    steps = gait.walk(params)
    d7 = GEOMETRY.d7
    centres = [np.array([st.support_x, -d7 if st.support == "right" else d7]) + sole_centre(st.support) for st in steps]
    first = gait.step_pattern(params, 0, [0.0])
    last = gait.step_pattern(params, len(steps) - 1, [params.T1])
    start = (centres[0] + (np.asarray(first.foot)[0, :2] + sole_centre(validation.other_side(steps[0].support)))) / 2
    end = (centres[-1] + (np.asarray(last.foot)[0, :2] + sole_centre(validation.other_side(steps[-1].support)))) / 2
    feet = [start] + centres + [end]
    period = params.T1 + settings.double_support
    # knots: (time the ramp to the next point starts, its duration)
    t0 = [settings.prologue / 2] + [settings.prologue + i * period + params.T1 for i in range(len(steps))]
    length = [settings.prologue / 2] + [settings.double_support] * (len(steps) - 1) + [settings.epilogue / 2]
    out = np.repeat(start[None], len(t), axis=0)
    for i in range(len(feet) - 1):
        c, _, _ = gait.ramp(t - t0[i], length[i])
        out = np.where((t >= t0[i])[:, None], feet[i] + np.asarray(c)[:, None] * (feet[i + 1] - feet[i]), out)
    return out


def _sample(states: np.ndarray, h: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The CoM (c, ċ, c̈) (N, 2 each) at times t from the states every h with constant jerk in between (exact)."""
    k = np.clip(np.floor(t / h + 1e-9).astype(int), 0, states.shape[0] - 2)
    s = (t - k * h)[:, None]
    x0, x1 = states[k], states[k + 1]
    jerk = (x1[:, 2] - x0[:, 2]) / h
    c = x0[:, 0] + x0[:, 1] * s + x0[:, 2] * s**2 / 2 + jerk * s**3 / 6
    dc = x0[:, 1] + x0[:, 2] * s + jerk * s**2 / 2
    ddc = x0[:, 2] + jerk * s
    return c, dc, ddc


def references(
    params: gait.GaitParameters, dt: float, model: str = "thesis-legs", settings: PreviewSettings = PreviewSettings()
) -> gait.References:
    """Joint references of the preview walk: :func:`naodyn.gait.joint_references` on :func:`pattern`, with the
    defaults of :func:`naodyn.gait.references`. ``model``: ``thesis-legs`` or ``nao-h25-legs`` (the CoM offset δ uses
    its masses; the references carry it, :meth:`naodyn.gait.References.check_model`)."""
    return gait.joint_references(pattern(params, dt, model, settings).pattern, model)
