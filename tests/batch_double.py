"""TEST DOUBLE of ``naodyn.sim.batch`` (the batch engine another engineer is building; not in this tree yet).

It implements the engine's contract — ``Walk`` and ``simulate_batch(model, walks, controller, integrator, saturate,
threads, max_velocity, progress) -> list[Result | SimulationDiverged]`` — with one :func:`naodyn.sim.chain.simulate`
per walk, for unperturbed walks only (gains, mass factor and CoM offset at their defaults); a perturbed walk raises,
since the single-run simulator cannot apply the perturbation. :func:`install` puts it in ``sys.modules`` as
``naodyn.sim.batch`` (in the test process, and on Dask workers via ``client.run(install)``); ``calls`` records every
call (model, walks) in the process that made it.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import naodyn.sim
from naodyn import gait
from naodyn.errors import SimulationDiverged
from naodyn.io.result import Result
from naodyn.sim import chain


@dataclass(frozen=True)
class Walk:
    references: gait.References
    gains: tuple[float, float, float] = (1.0, 1.0, 1.0)
    mass_factor: float = 1.0
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


calls: list[tuple[str, list[Walk]]] = []


def simulate_batch(
    model: str,
    walks: Sequence[Walk],
    controller: str = "pid",
    integrator: str = "auto",
    saturate: bool = False,
    threads: int | None = None,
    max_velocity: float = 1000.0,
    progress: Callable[[int, int], None] | None = None,
) -> list[Result | SimulationDiverged]:
    calls.append((model, list(walks)))
    out: list[Result | SimulationDiverged] = []
    for w in walks:
        if w.gains != (1.0, 1.0, 1.0) or w.mass_factor != 1.0 or w.com_offset != (0.0, 0.0, 0.0):
            raise NotImplementedError("the test double of naodyn.sim.batch runs unperturbed walks only")
        try:
            out.append(
                chain.simulate(
                    model, w.references, controller, integrator=integrator, saturate=saturate, max_velocity=max_velocity
                )
            )
        except SimulationDiverged as exc:
            out.append(exc)
    return out


def install() -> None:
    """Make ``naodyn.sim.batch`` this double in the calling process."""
    module = sys.modules[__name__]
    sys.modules["naodyn.sim.batch"] = module
    naodyn.sim.batch = module  # type: ignore[attr-defined]


def dask_setup(worker: object) -> None:
    """Dask's preload hook (``distributed.worker.preload = ["batch_double"]``): install the double on a worker."""
    install()
