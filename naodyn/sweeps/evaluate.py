"""One chunk of a sweep's walks → their rows: references, the batch simulation, the metrics of ``naodyn walk``.

:func:`evaluate_chunk` is the task a Dask worker runs (:mod:`naodyn.sweeps.run`). For each
:class:`~naodyn.sweeps.spec.Case` it builds the walk's gait parameters (the spec's gait with the varied ``gait.*``
values), its references exactly as ``naodyn walk`` does (:func:`naodyn.sim.settings.references`, then the seeded
initial offset of :func:`naodyn.sim.settings.perturbed`), and a :class:`naodyn.sim.Walk` with the varied gain
factors, mass factor and CoM offset; the chunk's walks run in one :func:`naodyn.sim.simulate_batch` call, and
each result is reduced by the same code as ``naodyn walk``'s summary (:func:`naodyn.sim.metrics.chain_report`,
:func:`naodyn.sim.metrics.metrics`).

**Shared references.** The references depend on the gait parameters, pattern, model, dt and steps only — not on
the gains, masses, CoM offset or initial perturbation — so each distinct gait's are computed once per process
(:func:`_references`, an LRU cache of :data:`REFERENCE_CACHE` gaits; its arrays are read-only) and shared by every
walk of that gait, in this chunk and in the later chunks the same worker runs; the perturbation copies ``q_ref``
before it offsets its first row (:func:`naodyn.sim.settings.perturbed`), so no walk sees another's.

A row depends on its case alone — not on the chunk, its size or the machine — so a sweep's rows are the same
whichever worker ran them. A walk whose varied gait values the gait refuses (a reach or balance limit) is
``rejected`` with the gait's message and not simulated; a walk that stopped before its end — its velocity ran away
(:class:`~naodyn.errors.SimulationDiverged`), or a support switch could not be made (its IK at a stretched knee,
as ``naodyn walk`` would fail there) — is ``diverged`` with no metrics; the other walks of its chunk go on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

from naodyn import gait, validation
from naodyn.errors import NaodynError
from naodyn.gait.gait_parameters import GaitParameters, RawParameters
from naodyn.sim import metrics, run
from naodyn.sim.settings import WalkSettings, perturbed, references
from naodyn.sweeps.spec import Case, Spec

#: The distinct gaits whose references a process keeps (:func:`_references`).
REFERENCE_CACHE = 8


@dataclass(frozen=True)
class Row:
    """The outcome of one walk: its case's index, varied values and perturbation seed; the metrics of
    :func:`naodyn.sim.metrics.metrics` (None when rejected or diverged); whether it diverged (None when rejected);
    the gait's refusal (None when the walk ran)."""

    index: int
    values: tuple[Any, ...]
    seed: int
    metrics: dict[str, float | bool] | None
    diverged: bool | None
    rejected: str | None


def values(spec: Spec, case: Case) -> dict[str, Any]:
    """The case's varied values by key (``gait.f_c`` → 0.03)."""
    return {v.key: x for v, x in zip(spec.vary, case.values)}


def gait_overrides(spec: Spec, case: Case) -> dict[str, Any]:
    """The case's ``gait.*`` values by GaitParameters field."""
    return {k.removeprefix("gait."): x for k, x in values(spec, case).items() if k.startswith("gait.")}


def raw_parameters(spec: Spec, case: Case) -> RawParameters:
    """The case's gait parameters without validation: for the sample estimate before anything is allocated
    (:func:`naodyn.gait.patterns.reference_budget`)."""
    return replace(spec.params._raw(), **gait_overrides(spec, case))


def settings(spec: Spec, case: Case) -> WalkSettings:
    """The ``naodyn walk`` settings of the case: the spec's walk with its varied initial perturbation and seed."""
    perturb = values(spec, case).get("start.perturb", spec.walk.perturb)
    return replace(spec.walk, perturb=perturb, seed=case.seed)


@lru_cache(maxsize=REFERENCE_CACHE)
def _references(settings: WalkSettings, params: GaitParameters, cap: int) -> gait.References:
    """:func:`naodyn.sim.settings.references` of ``settings`` (without perturbation) and ``params``, computed once
    per process for each gait and sample cap ``cap`` (the cap in force, part of the key so that a smaller cap still
    refuses)."""
    with validation.sample_cap(cap):
        return references(settings, params)


def _prepare(spec: Spec, case: Case) -> tuple[WalkSettings, gait.References] | str:
    """The case's settings and (perturbed) references, or the gait's message if it refuses the varied values; the
    unperturbed references are shared with every case of the same gait (:func:`_references`)."""
    s = settings(spec, case)
    try:
        overrides = gait_overrides(spec, case)
        params = replace(spec.params, **overrides) if overrides else spec.params  # replace re-checks the reach
        shared = _references(replace(s, perturb=0.0, seed=0), params, validation.max_samples())
        return s, perturbed(shared, s)
    except NaodynError as exc:
        return str(exc)


def evaluate_chunk(cases: Sequence[Case], spec: Spec, max_samples: int | None = None, threads: int = 1) -> list[Row]:
    """The rows of ``cases`` (module docstring), in their order; ``max_samples`` is the sample cap in force where
    the sweep was started (:func:`naodyn.validation.sample_cap`; a worker has no other way to know it); ``threads``
    the OpenMP threads of the batch (1 on a Dask worker, which has a core of its own; the cores for the inline
    scheduler). The rows do not depend on ``threads``."""
    with validation.sample_cap(max_samples):
        prepared = [_prepare(spec, c) for c in cases]
        walks = []
        for case, p in zip(cases, prepared):
            if isinstance(p, str):
                continue
            v = values(spec, case)
            walks.append(
                run.Walk(
                    references=p[1],
                    gains=(v.get("gains.kp", 1.0), v.get("gains.kv", 1.0), v.get("gains.ki", 1.0)),
                    mass_factor=v.get("model.mass", 1.0),
                    com_offset=(v.get("model.com_x", 0.0), v.get("model.com_y", 0.0), v.get("model.com_z", 0.0)),
                )
            )
        w = spec.walk
        batch = (
            run.simulate_batch(
                walks, w.controller, model=w.model, integrator=w.integrator, saturate=w.saturate, threads=threads
            )
            if walks
            else run.Batch()
        )
    rows = []
    simulated = 0  # the index of the case's walk in the batch
    for case, p in zip(cases, prepared):
        if isinstance(p, str):
            rows.append(Row(case.index, case.values, case.seed, None, None, p))
            continue
        simulated += 1
        if simulated - 1 in batch.errors:  # it stopped before its end: a divergence or an impossible switch
            rows.append(Row(case.index, case.values, case.seed, None, True, None))
        else:
            report = metrics.chain_report(batch.results[simulated - 1], p[0], p[1], 0.0)
            rows.append(Row(case.index, case.values, case.seed, metrics.metrics(report), False, None))
    return rows
