"""What one closed-loop walk simulates (:class:`WalkSettings`, the options of ``naodyn walk`` and the ``walk`` table of
a sweep spec) and its joint references: the gait's, under the settings' pattern, for their model, sampled every dt,
with an optional seeded initial-posture offset."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from naodyn import gait, validation
from naodyn.errors import OutOfRange
from naodyn.gait import patterns
from naodyn.sim import wholebody


@dataclass(frozen=True)
class WalkSettings:
    """What to simulate: gait name or TOML path, model, controller, integrator, step dt (s), number of steps (None:
    the gait's own), effort saturation, an optional random initial-state perturbation (rad, seeded), and the pelvis
    pattern (``cycloidal``: the thesis' chapter 4; ``preview``: Kajita's ZMP preview control,
    :mod:`naodyn.gait.preview`)."""

    gait: str = "table6.1"
    model: str = "thesis-legs"
    controller: str = "pid"
    integrator: str = "auto"
    dt: float = 1e-3
    steps: int | None = None
    saturate: bool = False
    perturb: float = 0.0
    seed: int = 0
    pattern: str = "cycloidal"


#: The range of the simulation step dt (s): 10 µs to 10 ms.
DT_RANGE = (1e-5, 1e-2)
#: The largest random initial-posture offset (rad) of ``perturb``.
MAX_PERTURB = 0.1


def references(settings: WalkSettings, params: gait.GaitParameters | None = None) -> gait.References:
    """The joint references of the settings' gait — or of ``params`` when given (a sweep's varied parameters) — with
    ``steps`` overridden when given, sampled every dt; their number of samples is estimated first and refused beyond
    the cap (:func:`naodyn.gait.patterns.reference_budget`).
    """
    validation.real("dt", settings.dt, low=DT_RANGE[0], high=DT_RANGE[1], unit="s")
    if settings.model == "nao-h25":
        validation.choice("whole-body controller", settings.controller, wholebody.CONTROLLERS)
        if settings.integrator not in ("auto", "implicit-pd"):
            raise OutOfRange("integrator", settings.integrator, "auto or implicit-pd for the whole-body model nao-h25")
        if settings.controller == "qp" and settings.saturate:
            raise OutOfRange("saturate", True, "off with the qp controller (its torques are within the limits)")
    elif settings.controller == "qp":
        raise OutOfRange("controller", "qp", f"a whole-body controller: with model nao-h25, not {settings.model}")
    params = gait.parameters(settings.gait) if params is None else params
    patterns.reference_budget(params, settings.pattern, settings.dt, settings.steps)  # the sample cap, by arithmetic
    if settings.steps is not None:
        params = replace(params, steps=validation.integer("steps", settings.steps, low=1))
    return patterns.pattern_references(params, settings.pattern, settings.model, settings.dt)


def perturbed(refs: gait.References, settings: WalkSettings) -> gait.References:
    """The references with a seeded random offset (uniform in ±perturb rad) on the first sample, where the
    simulation starts: the loop then has to recover from an initial error."""
    if settings.perturb == 0.0:
        return refs
    perturb = validation.real("perturb", settings.perturb, low=0.0, high=MAX_PERTURB, low_open=True, unit="rad")
    seed = validation.integer("seed", settings.seed, low=0)
    q = np.array(refs.q_ref)
    q[0] += np.random.default_rng(seed).uniform(-perturb, perturb, q.shape[1])
    return replace(refs, q_ref=q)  # the simulation starts from the first sample: a perturbed initial posture
