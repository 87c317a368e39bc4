"""The independent numeric check of a :class:`~naodyn.dynamics.symbolic.generated.LagrangianModel`: forward kinematics
and geometric Jacobians of the same :class:`~naodyn.dynamics.symbolic.serial_chain.SerialChain` in NumPy, no step
shared with the symbolic derivation; G, C and τ of eq. 3.54 from central differences of K (eq. 3.42) and V
(eq. 3.51)."""

from __future__ import annotations

import math

import numpy as np

from naodyn.dynamics.symbolic.generated import LagrangianModel
from naodyn.dynamics.symbolic.serial_chain import SerialChain


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    u = axis / np.linalg.norm(axis)
    k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def _numeric(chain: SerialChain, q: np.ndarray) -> tuple[float, np.ndarray]:
    """The potential V and the mass matrix M (K = ½ θ̇ᵀMθ̇) at θ, numerically: forward kinematics and geometric
    Jacobians in NumPy, no step shared with the symbolic derivation."""
    n = chain.dof
    rot, pos = chain.base[:3, :3], chain.base[:3, 3]
    frames_r, frames_o = [rot], [pos]
    axes, origins = np.zeros((n, 3)), np.zeros((n, 3))
    revolute = np.array([k == "revolute" for k in chain.kinds])
    for j in range(n):
        placement = chain.placements[j]
        pos = pos + rot @ placement[:3, 3]
        rot = rot @ placement[:3, :3]
        axis = np.asarray(chain.axes[j], dtype=float)
        axes[j] = rot @ (axis / np.linalg.norm(axis))
        origins[j] = pos
        if revolute[j]:
            rot = rot @ _rotation(axis, q[j])
        else:
            pos = pos + q[j] * axes[j]
        frames_r.append(rot)
        frames_o.append(pos)
    g_norm = float(np.linalg.norm(chain.gravity))
    up = -chain.gravity / g_norm if chain.height_axis is None else np.asarray(chain.height_axis, dtype=float)
    potential, mass = 0.0, np.zeros((n, n))
    for b in chain.bodies:
        r = frames_r[b.joint]
        p = frames_o[b.joint] + r @ b.com
        jv, jw = np.zeros((n, 3)), np.zeros((n, 3))  # rows: the velocity per unit rate of each joint
        jv[: b.joint] = np.where(
            revolute[: b.joint, None], np.cross(axes[: b.joint], p - origins[: b.joint]), axes[: b.joint]
        )
        w = b.omega_joint or b.joint
        jw[:w] = axes[:w] * revolute[:w, None]
        jw_local = jw @ r  # rows: Rᵀ·axis
        mass += b.mass * jv @ jv.T + jw_local @ b.inertia @ jw_local.T
        potential += b.mass * g_norm * float(up @ p)
    return potential, mass


def reference_errors(model: LagrangianModel, chain: SerialChain, seed: int = 0) -> dict[str, float]:
    """Relative errors of ``model`` against the numeric evaluation of ``chain`` at one seeded random state (θ in
    [−π, π], θ̇ in [−2, 2], θ̈ in [−10, 10]): K, V, M exactly; G = ∂V/∂θ, C = Ṁθ̇ − ∂K/∂θ and τ = Mθ̈ + C + G with
    central differences (step 1e-5). Each error is max |model − reference| divided by max |reference| of that
    quantity plus 1e-9 of the largest reference value of all (so that a zero quantity is compared absolutely)."""
    n = chain.dof
    rng = np.random.default_rng(seed)
    q, dq, ddq = rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-10, 10, n)
    h = 1e-5
    potential, mass = _numeric(chain, q)
    gravity, dk_dq = np.zeros(n), np.zeros(n)
    for i in range(n):
        step = np.zeros(n)
        step[i] = h
        (v_plus, m_plus), (v_minus, m_minus) = _numeric(chain, q + step), _numeric(chain, q - step)
        gravity[i] = (v_plus - v_minus) / (2 * h)
        dk_dq[i] = 0.5 * dq @ (m_plus - m_minus) @ dq / (2 * h)
    m_dot = (_numeric(chain, q + h * dq)[1] - _numeric(chain, q - h * dq)[1]) / (2 * h)
    coriolis = m_dot @ dq - dk_dq
    reference = {
        "K": np.array([0.5 * dq @ mass @ dq]),
        "V": np.array([potential]),
        "M": mass,
        "G": gravity,
        "C": coriolis,
        "tau": mass @ ddq + coriolis + gravity,
    }
    k, v = model.energy(q, dq)
    got = {
        "K": np.array([k]),
        "V": np.array([v]),
        "M": model.mass_matrix(q),
        "G": model.gravity(q),
        "C": model.coriolis(q, dq),
        "tau": model.tau(q, dq, ddq),
    }
    largest = max(float(np.abs(r).max()) for r in reference.values())
    errors = {}
    for what, r in reference.items():
        diff = np.abs(got[what] - r).max()
        errors[what] = float(diff / (np.abs(r).max() + 1e-9 * largest)) if np.isfinite(diff) else math.inf
    return errors
