"""The exception types of naodyn, in one place.

Every error raised on bad input names the bad value and the valid choices or range, so that a user (or the
``naodyn`` command, which prints the message on one line and exits with status 2) can fix the call without
reading a stack trace.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from naodyn.formatting import bound, bytes_text, count_text, number


class NaodynError(Exception):
    """Base class of every error naodyn raises on purpose."""


class InvalidChoice(NaodynError, ValueError):
    """A name (model, support side, joint, ...) that is not one of the valid choices."""

    def __init__(self, what: str, value: object, choices: Iterable[object]):
        self.what = what
        self.value = value
        self.choices = tuple(choices)
        listed = ", ".join(number(c) for c in self.choices)
        super().__init__(f"unknown {what} {number(value)}; valid choices: {listed}")


class InvalidShape(NaodynError, ValueError):
    """An array of the wrong length or shape (e.g. a joint vector of a model with another nq)."""

    def __init__(self, what: str, shape: tuple[int, ...], expected: tuple[int, ...]):
        self.what = what
        self.shape = tuple(shape)
        self.expected = tuple(expected)
        super().__init__(f"{what} has shape {self.shape}; expected shape {self.expected}")


class NonFiniteValue(NaodynError, ValueError):
    """An array entry that is NaN or infinite."""

    def __init__(self, what: str, index: int, value: float):
        self.what = what
        self.index = index
        self.value = value
        super().__init__(f"{what}[{index}] = {number(value)} is not finite; every entry must be a finite real number")


class OutOfRange(NaodynError, ValueError):
    """A scalar parameter outside its valid range."""

    def __init__(self, what: str, value: object, valid: str):
        self.what = what
        self.value = value
        self.valid = valid
        super().__init__(f"{what} = {number(value)} is out of range; valid: {valid}")


class TooLarge(NaodynError, ValueError):
    """A run that would allocate more samples than the cap (:func:`naodyn.validation.sample_budget`), refused before
    anything is allocated.

    ``what`` names what would be allocated, ``count`` the estimated number of samples (a float: it may be huge or
    infinite), ``cap`` the cap in samples and ``nbytes`` the estimated memory (bytes).
    """

    def __init__(self, what: str, count: float, cap: int, nbytes: float, raise_with: str):
        self.what = what
        self.count = count
        self.cap = cap
        self.nbytes = nbytes
        super().__init__(
            f"{what} would need {count_text(count)} samples ({bytes_text(nbytes)}); valid: at most {cap:,} samples "
            f"(raise the cap with {raise_with})"
        )


class GeneratedFileMismatch(NaodynError):
    """A committed generated file (e.g. a URDF under ``urdf/``) differs from what its generator writes now."""


class UnreachablePose(NaodynError, ValueError):
    """An inverse-kinematics target that a leg cannot reach: its hip–ankle distance is outside the leg's span.

    ``distance`` is the hip–ankle distance the target needs, ``valid`` the span (m) the leg covers, and ``excess``
    the distance (m) by which the target is out of reach.
    """

    def __init__(self, leg: str, distance: float, valid: tuple[float, float], sample: int | None = None):
        self.leg = leg
        self.distance = distance
        self.valid = valid
        lo, hi = valid
        self.excess = distance - hi if distance > hi else lo - distance
        self.sample = sample
        where = "" if sample is None else f" (target {sample})"
        super().__init__(
            f"{leg} leg{where}: the target needs a hip–ankle distance of {distance:.6f} m, out of reach by "
            f"{self.excess:.6f} m; the leg spans [{lo:.6f}, {hi:.6f}] m"
        )


class NearSingular(NaodynError, ValueError):
    """An inverse-kinematics solution with a (nearly) stretched knee, where the leg Jacobian is close to singular.

    ``knee`` is the knee angle (rad) the target needs and ``min_knee`` the smallest accepted bend (rad); ``theta``
    holds the solution θ1 … θ12 (rad) for a caller that wants it anyway.
    """

    def __init__(self, leg: str, knee: float, min_knee: float, theta: object = None, sample: int | None = None):
        self.leg = leg
        self.knee = knee
        self.min_knee = min_knee
        self.theta = theta
        self.sample = sample
        where = "" if sample is None else f" (target {sample})"
        super().__init__(
            f"{leg} leg{where}: knee angle {knee:.6f} rad is nearly stretched (near-singular Jacobian); "
            f"valid: |knee| >= {min_knee:.6f} rad"
        )


class NotConverged(NaodynError, RuntimeError):
    """An iterative solver (the Newton refinement of the leg IK) that did not reach its tolerance."""

    def __init__(self, what: str, residual: float, tolerance: float, iterations: int):
        self.what = what
        self.residual = residual
        self.tolerance = tolerance
        self.iterations = iterations
        super().__init__(
            f"{what} did not converge: residual {residual:.3e} after {iterations} iterations; tolerance {tolerance:.1e}"
        )


class JointLimitViolation(NaodynError, ValueError):
    """A joint angle outside NAO's position range (docs/sources.md#S-10, :data:`naodyn.models.nao_h25.JOINTS`).

    ``joint`` is the NAOqi name, ``time`` the time (s) of the first offending sample, ``value`` its angle (rad),
    ``limit`` the bound it crosses and ``valid`` the joint's range (lower, upper), rad.
    """

    def __init__(self, joint: str, time: float, value: float, valid: tuple[float, float]):
        self.joint = joint
        self.time = time
        self.value = value
        self.valid = valid
        self.limit = valid[1] if value > valid[1] else valid[0]
        super().__init__(
            f"{joint} = {value:.6f} rad at t = {time:.3f} s is outside its range [{valid[0]:.6f}, {valid[1]:.6f}] rad"
        )


class VelocityLimitViolation(NaodynError, ValueError):
    """A joint that would move faster than NAO's velocity limit (docs/sources.md#S-1: 4.16174 or 6.40239 rad/s).

    ``joint`` is the NAOqi name, ``time`` the time (s, from the start of the exported motion) of the fastest sample,
    ``value`` its speed (rad/s), ``limit`` the joint's velocity limit (rad/s) and ``needed_scale`` the uniform time
    scale (slow-down factor) at which the motion would fit. ``time_scale``, when given, is the time scale that was
    asked for: the message then says that it is too small.
    """

    def __init__(
        self, joint: str, time: float, value: float, limit: float, needed_scale: float, time_scale: float | None = None
    ):
        self.joint = joint
        self.time = time
        self.value = value
        self.limit = limit
        self.needed_scale = needed_scale
        self.time_scale = time_scale
        cause = "" if time_scale is None else f"time scale {time_scale:g} is too small for NAO's velocity limits: "
        super().__init__(
            f"{cause}{joint} would move at {value:.4f} rad/s at t = {time:.3f} s; valid: |velocity| <= {limit} rad/s; "
            f"slow the motion down by a time scale >= {needed_scale:.4g} (or use time scale 'auto')"
        )


class HipYawPitchConflict(NaodynError, ValueError):
    """LHipYawPitch and RHipYawPitch references that one hip yaw-pitch motor cannot both follow (docs/sources.md#S-3f).

    ``time`` (s) is the first sample where they differ by more than ``tolerance`` (rad); ``left`` and ``right``
    are the two angles there (rad).
    """

    def __init__(self, time: float, left: float, right: float, tolerance: float):
        self.time = time
        self.left = left
        self.right = right
        self.tolerance = tolerance
        super().__init__(
            f"LHipYawPitch = {left:.6f} rad and RHipYawPitch = {right:.6f} rad at t = {time:.3f} s differ by "
            f"{abs(left - right):.3e} rad; one motor drives both, valid: |difference| <= {tolerance:.1e} rad"
        )


class ReferenceModelMismatch(NaodynError, ValueError):
    """Joint references simulated on another model than the one their IK ran on
    (:meth:`naodyn.gait.References.check_model`): the references of ``thesis-legs`` and ``nao-h25-legs`` differ (the
    preview walk's by 35 mrad). ``needed``: the model references for ``simulated_on`` are made with."""

    def __init__(self, made_for: str, simulated_on: str, needed: str):
        self.made_for, self.simulated_on, self.needed = made_for, simulated_on, needed
        super().__init__(
            f"references made for {made_for!r}, simulated on {simulated_on!r}; "
            f"simulating {simulated_on!r} takes references made with model={needed!r}"
        )


class InvalidExportFile(NaodynError, ValueError):
    """A file that is not a valid naodyn motion export (NAOqi JSON, Webots .motion, CSV or NPZ table)."""


class MeshcatError(NaodynError, RuntimeError):
    """The meshcat server (started by :mod:`naodyn.viz.server`) did not start or did not answer in time."""


class OutputNotWritable(NaodynError, OSError):
    """A file naodyn was asked to write (e.g. an HTML recording) that cannot be written."""


class SimulationDiverged(NaodynError, RuntimeError):
    """A simulation whose state became non-finite or ran away: at time ``time`` (s) the speed ``norm`` — the
    2-norm of ``quantity`` over all joints — passed ``limit`` (or a value was not finite); joint ``joint`` (1-based,
    the result's order) is the fastest, at ``value``."""

    def __init__(self, time: float, joint: int, quantity: str, value: float, limit: float, norm: float):
        self.time, self.joint, self.quantity, self.value, self.limit, self.norm = (
            time,
            joint,
            quantity,
            value,
            limit,
            norm,
        )
        super().__init__(
            f"simulation diverged at t = {time:.4f} s: speed ||{quantity}|| = {norm:.6g} over all joints "
            f"(limit {bound(limit)}), the fastest joint {joint} at {number(value)}; use a stable integrator "
            "(implicit-pd), a smaller dt or softer gains"
        )


def diverged(time: float, quantity: str, v: Any, limit: float) -> SimulationDiverged:
    """The :class:`SimulationDiverged` of a velocity vector ``v`` whose 2-norm passed ``limit`` at ``time``: the
    first non-finite entry, else the largest in magnitude, named as the fastest joint."""
    import numpy as np

    v = np.asarray(v, dtype=float)
    bad = ~np.isfinite(v)
    j = int(np.argmax(bad)) if bad.any() else int(np.argmax(np.abs(v)))
    return SimulationDiverged(time, j + 1, quantity, float(v[j]), limit, float(np.sqrt(v.dot(v))))


class PhysicsCheckDiverged(NaodynError, RuntimeError):
    """An unstable MuJoCo run of ``naodyn verify``: it issued a warning (a non-finite or huge acceleration, a full
    contact or constraint buffer), its state became non-finite, or a servo's torque chattered between its limits (the
    step's instability), at time ``time`` (s) with servo stiffness ``stiffness``; a failure of the simulation, not
    a finding about the walk (not a fall)."""

    def __init__(self, time: float, stiffness: float, problem: str):
        self.time, self.stiffness, self.problem = time, stiffness, problem
        super().__init__(
            f"the MuJoCo run diverged (an unstable simulation, not a fall) at t = {time:.4f} s (servo stiffness "
            f"{number(stiffness)} N m/rad): {problem}; try a lower --stiffness"
        )


class InvalidGaitFile(NaodynError, ValueError):
    """A gait parameter file that cannot be read or is not valid TOML."""


class UnsupportedMimicJoint(NaodynError, ValueError):
    """A mimic joint whose uncoupled twin naodyn cannot derive (it handles 1-dof revolute and prismatic joints).

    ``joint`` is the mimicking joint's name and ``reason`` says what is unsupported.
    """

    def __init__(self, joint: str, reason: str):
        self.joint = joint
        self.reason = reason
        super().__init__(
            f"mimic joint {joint!r}: {reason}; naodyn's dynamics of mimic models need a 1-dof revolute or prismatic "
            "mimicking joint (Pinocchio 4.1's crba, computeCoriolisMatrix and aba are wrong or refused on mimic models)"
        )


class InvalidHost(NaodynError, ValueError):
    """A viewer address that is not an IP literal or ``localhost``."""

    def __init__(self, value: object):
        self.value = value
        super().__init__(
            f"viewer host {value!r} is not an IP address or 'localhost'; "
            "valid: an IPv4 or IPv6 literal such as 127.0.0.1 (the default), ::1, 192.168.1.20 or 0.0.0.0 (every "
            "interface), or localhost (127.0.0.1)"
        )


class InvalidStraightLine(NaodynError, ValueError):
    """Straight-line code data (a cached entry of the symbolic model) outside the closed grammar of
    :mod:`naodyn.dynamics.symbolic.straight_line`: it is refused, never compiled."""


class UnusableCacheWarning(UserWarning):
    """A cache folder or entry of the symbolic model that naodyn does not use (the message names the path and the
    reason); the model is derived in memory instead."""


class MissingParameter(NaodynError, ValueError):
    """A required parameter that a file (e.g. a gait TOML file) does not give."""

    def __init__(self, what: str, name: str, required: Iterable[str], hint: str = ""):
        self.what = what
        self.name = name
        self.required = tuple(required)
        super().__init__(f"missing {what} {name!r}; required: {', '.join(self.required)}{hint}")


class UsageError(NaodynError, ValueError):
    """A command line the ``naodyn`` parser cannot read (an unknown option or command, a missing value)."""


class InfeasibleControl(NaodynError, RuntimeError):
    """A whole-body QP (:mod:`naodyn.control.whole_body`) that ProxQP did not solve: at time ``time`` (s) it ended with
    ``status`` (e.g. ``PROXQP_PRIMAL_INFEASIBLE``); ``constraint`` names the constraint family whose removal alone
    makes it solvable (one of :data:`naodyn.control.whole_body.FAMILIES`: torque-limit, unilateral-contact,
    friction, centre-of-pressure), or None if no single one does."""

    def __init__(self, time: float, status: str, constraint: str | None):
        self.time, self.status, self.constraint = time, status, constraint
        cause = (
            f"the {constraint} constraints make it infeasible (it solves without them)"
            if constraint is not None
            else "no single constraint family explains it (it stays unsolved with each one dropped)"
        )
        super().__init__(f"whole-body QP not solved at t = {time:.4f} s ({status}): {cause}")


class NotBatched(NaodynError, ValueError):
    """An option the batched simulation (:func:`naodyn.sim.simulate_batch`) does not run, with the reason and
    the way to run it (one walk at a time)."""

    def __init__(self, what: str, value: object, reason: str):
        self.what, self.value, self.reason = what, value, reason
        super().__init__(
            f"{what} {number(value)} is not batched: {reason}; run it walk by walk with naodyn.sim.simulate"
        )


class InvalidSweepSpec(NaodynError, ValueError):
    """A sweep specification (``naodyn sweep SPEC.toml``) that cannot be read, is not valid TOML, or has a table
    or value of the wrong kind; the message names the file and the key."""


class SweepMismatch(NaodynError, ValueError):
    """A sweep output folder that holds the chunks of another specification: resuming into it would mix two
    sweeps."""


class SchedulerUnreachable(NaodynError, OSError):
    """A Dask scheduler address (``naodyn sweep --scheduler``) that does not answer in time, or does not answer as a
    Dask scheduler."""


class InvalidSecurityFile(NaodynError, ValueError):
    """A ``naodyn sweep --security FILE`` that cannot be read, is not valid TOML, or names a certificate or key file
    that is not there; the message names the file and the key."""


class WorkerFailed(NaodynError, RuntimeError):
    """A sweep's chunk that did not come back from a Dask worker as rows: its task failed there (the worker's one
    line), or the worker stopped; no exception or traceback of a worker is ever unpickled here."""


class InvalidWorkerRows(NaodynError, ValueError):
    """Rows that came back from where their chunk ran (a Dask worker, or this process) and are not the rows of the
    chunk it was sent: another spec's hash, other samples, a value of the wrong type or out of range
    (:func:`naodyn.sweeps.received.check`). Nothing of them is used."""
