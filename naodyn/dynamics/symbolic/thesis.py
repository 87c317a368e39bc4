"""The thesis' Euler–Lagrange model (section 3.5, docs/thesis.md#dynamics) as a
:class:`~naodyn.dynamics.symbolic.serial_chain.SerialChain`, as corrected or with the printed errata.

**Errata.** ``variant=AS_CORRECTED`` (default) is the model as docs/thesis.md#dynamics states it precisely;
:class:`Errata` switches each dynamics-changing erratum of the printed thesis back on, one switch each
(``AS_PRINTED`` turns all of them on):

=========================  =====  ===============================================  ==========================
switch                     where  what the printed thesis does                     measured effect on τ
=========================  =====  ===============================================  ==========================
``eq_3_1_sign``            E-2    eq. 3.1 with +r_j sin α_j in entry (2, 4):       25 %; G exact at 7–12
                                  moves joint 7 (r7 = r67) and the free leg
``table_3_5_d10_d11``      E-3    free thigh d10 = 102.9 mm, free tibia            0.3 %; G exact at 11, 12
                                  d11 = 100 mm (swapped)
``omega5_for_m4``          E-5    eq. 3.42 pairs m4 (frame 9) with ω5              0.6 %; none at 10–12, G exact
``torso_com_from_pelvis``  E-6    Table 3.8's torso vector applied from P          10 %; none at 7–12
                                  (Table 3.1's o6) instead of the hip centre
``height_along_z0``        E-7    eqs. 3.45–3.51 take h_c along z0 (forward)       77 %; M and C exact
=========================  =====  ===============================================  ==========================

"Measured effect": the largest |τ_printed − τ_Pinocchio| over 100 random states (θ ∈ [−π, π], θ̇ ∈ [−2, 2] rad/s,
θ̈ ∈ [−10, 10] rad/s²) relative to the largest |τ| there, right support; "exact" means equal to round-off.
``naodyn check`` reports them joint by joint, and ``notebooks/02_dynamics_crosscheck`` plots them.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from functools import cache

import numpy as np

from naodyn import validation
from naodyn.dynamics.symbolic.serial_chain import Body, SerialChain, Slot, varying
from naodyn.models import dh, params


@dataclass(frozen=True)
class Errata:
    """One switch per dynamics-changing erratum of the printed thesis (module docstring)."""

    eq_3_1_sign: bool = False
    table_3_5_d10_d11: bool = False
    omega5_for_m4: bool = False
    torso_com_from_pelvis: bool = False
    height_along_z0: bool = False

    @property
    def label(self) -> str:
        on = [f.name for f in fields(self) if getattr(self, f.name)]
        return "as_corrected" if not on else ("as_printed" if len(on) == len(fields(self)) else "+".join(on))


AS_CORRECTED = Errata()
AS_PRINTED = Errata(*(True for _ in fields(Errata)))

#: Each erratum switch alone, with its erratum number (docs/errata.md).
ERRATA: dict[str, tuple[str, Errata]] = {
    "eq_3_1_sign": ("E-2", Errata(eq_3_1_sign=True)),
    "table_3_5_d10_d11": ("E-3", Errata(table_3_5_d10_d11=True)),
    "omega5_for_m4": ("E-5", Errata(omega5_for_m4=True)),
    "torso_com_from_pelvis": ("E-6", Errata(torso_com_from_pelvis=True)),
    "height_along_z0": ("E-7", Errata(height_along_z0=True)),
}


def thesis_chain(support: str = "right", variant: Errata = AS_CORRECTED) -> SerialChain:
    """The thesis model of docs/thesis.md#dynamics as a :class:`SerialChain`: the chain of docs/conventions.md#dh-chain,
    the six masses on frames 2, 3, 6, 9, 10, 12 with eqs. 3.15 and 3.43–3.44 applied, gravity along −z of the world — or
    a printed variant.

    The numbers that some erratum changes (the translations of T_7, T_10, T_11, the torso CoM, the height axis, the
    weights of θ̇_6 … θ̇_9 in the ω that eq. 3.42 pairs with m4) are left ``free``, in every variant: the corrected
    model and every variant of one support side are one :meth:`SerialChain.family`, one derivation."""
    validation.support(support)
    return replace(_thesis_chain(support, variant), free=_errata_slots(support))


@cache
def _errata_slots(support: str) -> tuple[Slot, ...]:
    """The numbers that differ between the corrected chain and any printed variant."""
    return varying([_thesis_chain(support, v) for v in (AS_CORRECTED, *(e for _, e in ERRATA.values()))])


def _thesis_chain(support: str, variant: Errata) -> SerialChain:
    geometry = params.GEOMETRY
    if variant.table_3_5_d10_d11:  # E-3: free thigh and tibia lengths as Table 3.5 prints them
        geometry = replace(
            geometry,
            d10=params.TABLE_3_5_PRINTED_MM["d10"] * params.MM,
            d11=params.TABLE_3_5_PRINTED_MM["d11"] * params.MM,
        )
    chain = dh.leg_chain(support, geometry)
    placements = []
    for joint in chain.joints:
        p = joint.placement()
        if variant.eq_3_1_sign and joint.r:  # E-2: +r sin(alpha) instead of -r sin(alpha) in entry (2, 4) of eq. 3.1
            p[1, 3] = -p[1, 3]
        placements.append(p)
    # eq. 3.15 / 3.43 use the zero-pose frames of the corrected chain (the tables are world-oriented at q = 0)
    bodies = []
    for m in dh.lumped_masses(support):
        com, inertia = dh.mass_in_frame(chain, m)
        if variant.torso_com_from_pelvis and m.frame == chain.pelvis_joint:  # E-6: o6 = P, r67 further along z6
            com = com + np.array([0.0, 0.0, chain.pelvis_offset])
        omega = 5 if (variant.omega5_for_m4 and m.index == 4) else None  # E-5
        bodies.append(Body(m.frame, m.mass, com, inertia, omega, m.name))
    height = chain.base[:3, 2].copy() if variant.height_along_z0 else None  # E-7: z0 = x_M for the listing's TMO
    name = f"thesis-legs/{support}/{variant.label}"
    n = dh.N_JOINTS
    return SerialChain(
        name,
        chain.base,
        tuple(placements),
        tuple(np.array([0.0, 0, 1]) for _ in range(n)),
        ("revolute",) * n,
        tuple(bodies),
        height_axis=height,
    )
