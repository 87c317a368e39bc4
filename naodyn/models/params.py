"""Every number of the thesis' leg model, in SI units, with the thesis' printed value beside it.

The thesis (G. M. Ruiz López, "Control de marcha del robot humanoide NAO", 2015) gives its leg geometry in
Table 3.5 (mm), its centres of mass in Table 3.8 (mm, in frames parallel to the world frame at q = 0), its masses in
Table 3.9 (g) and its inertia tensors in Table 3.10 (units not stated; read as kg·m² about the centre of mass,
world-oriented at q = 0). The printed values are kept here verbatim (``*_PRINTED``); the SI values used everywhere
else are derived from them once, in this module. Each erratum (E-n) that changes a number is named where it does.

World frame M: x forward, **y left**, z up (erratum E-1: the thesis text says "y to the right", but its Table 3.8
signs and its code only fit y left); origin between the feet at ankle height at the start of the walk.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import sqrt

import numpy as np
from numpy.typing import NDArray

#: One millimetre and one gram, in SI units; the only place the thesis' units are converted.
MM = 1e-3
G = 1e-3

#: Gravitational acceleration g of eq. 3.51, the value of the thesis' code (m/s²); gravity acts along −z of the world
#: frame M. naodyn's one gravity constant (models of :func:`naodyn.load`, preview control, simulation).
GRAVITY = 9.81

# --------------------------------------------------------------------------------------------------------------
# Geometry: Table 3.5 and the MATLAB listing (lines 13–19)
# --------------------------------------------------------------------------------------------------------------

#: Table 3.5 exactly as printed (mm). Erratum E-3: d10 and d11 are swapped in print (the free leg runs
#: hip → knee → ankle, so d10 is the thigh and d11 the tibia; the listing sets ``d10 = d4``, ``d11 = d3``).
TABLE_3_5_PRINTED_MM = {"d3": 102.90, "d4": 100.0, "d10": 102.90, "d11": 100.0, "r6": 70.7106, "r7": 70.7106}

#: Lateral half distance between the hip centres (listing ``d7 = 0.05``; NAO HipOffsetY = 50 mm), mm.
HIP_OFFSET_Y_MM = 50.0


@dataclass(frozen=True)
class LegGeometry:
    """Link lengths of the thesis' leg chain (m).

    ``d3``/``d11`` are the tibia (ankle → knee), ``d4``/``d10`` the thigh (knee → hip); ``r67`` is the distance from
    each hip centre to the pelvis point P along the hip yaw-pitch axes (Table 3.5's r6 = r7 = 70.7106 mm, exactly
    50·√2 mm in the listing, ``d77 = 0.0707106781``); ``d7`` is half the distance between the hip centres.
    """

    d3: float
    d4: float
    d10: float
    d11: float
    r67: float
    d7: float

    @property
    def pelvis_height(self) -> float:
        """Height of the pelvis point P above the ankles at q = 0 (m): d3 + d4 + r67/√2 (Table 3.5: 252.9 mm)."""
        return self.d3 + self.d4 + self.r67 / sqrt(2.0)


#: The geometry naodyn uses: Table 3.5 with erratum E-3 resolved (d10 = thigh, d11 = tibia) and r6 = r7 = 50√2 mm.
GEOMETRY = LegGeometry(
    d3=TABLE_3_5_PRINTED_MM["d3"] * MM,  # 102.90 mm, tibia
    d4=TABLE_3_5_PRINTED_MM["d4"] * MM,  # 100 mm, thigh
    d10=TABLE_3_5_PRINTED_MM["d11"] * MM,  # E-3: printed d10 = 102.90, read as the thigh 100 mm
    d11=TABLE_3_5_PRINTED_MM["d10"] * MM,  # E-3: printed d11 = 100, read as the tibia 102.90 mm
    r67=HIP_OFFSET_Y_MM * sqrt(2.0) * MM,  # printed 70.7106 mm = 50·√2 mm rounded
    d7=HIP_OFFSET_Y_MM * MM,  # listing d7 = 0.05
)

#: The geometry exactly as Table 3.5 prints it (d10/d11 swapped, E-3), for the ``as_printed`` variants.
GEOMETRY_AS_PRINTED = LegGeometry(
    d3=TABLE_3_5_PRINTED_MM["d3"] * MM,
    d4=TABLE_3_5_PRINTED_MM["d4"] * MM,
    d10=TABLE_3_5_PRINTED_MM["d10"] * MM,
    d11=TABLE_3_5_PRINTED_MM["d11"] * MM,
    r67=TABLE_3_5_PRINTED_MM["r6"] * MM,
    d7=HIP_OFFSET_Y_MM * MM,
)

# --------------------------------------------------------------------------------------------------------------
# Masses: Tables 3.8, 3.9, 3.10 and eqs. 3.17–3.22
# --------------------------------------------------------------------------------------------------------------

#: Table 3.9 as printed (g), with the thesis' body names. Erratum E-12: m5 is printed "Tibia derecha" (right tibia)
#: but is the free (left, for right support) tibia.
TABLE_3_9_PRINTED_G = {
    1: (435.98, "Tibia derecha"),
    2: (605.72, "Fémur derecho"),
    3: (1026.28, "Torso"),
    4: (605.72, "Fémur Izquierdo"),
    5: (435.98, "Tibia derecha"),  # E-12: the free tibia
    6: (216.98, "Pie libre"),
}

#: Table 3.8 as printed (mm): CoM of mass c from the origin of the frame of the nearest joint below it, in axes
#: parallel to the world frame M at q = 0 (right-foot support; y left, E-1). Erratum E-23: m5's z (−64.03) differs
#: slightly from the 102.9 − 38.72 = 64.18 implied by m1; kept as printed.
TABLE_3_8_PRINTED_MM = {
    1: (3.66, -1.56, 38.72),
    2: (-3.68, 0.03, 66.79),
    3: (-4.80, 50.06, 127.27),
    4: (-3.38, -0.03, -33.21),
    5: (3.66, 1.52, -64.03),
    6: (24.89, 3.3, -32.08),
}

#: Table 3.10 as printed: diagonal inertia tensors (Ixx, Iyy, Izz) about the CoM, world-oriented at q = 0. The
#: units are not stated; read as kg·m². I6 = I1 looks copied (E-12); kept as printed.
TABLE_3_10_PRINTED = {
    1: (0.0012, 0.0012, 0.0006),
    2: (0.0018, 0.0018, 0.0010),
    3: (0.0049, 0.0047, 0.0016),
    4: (0.0018, 0.0018, 0.0010),
    5: (0.0012, 0.0012, 0.0006),
    6: (0.0012, 0.0012, 0.0006),
}

#: Eqs. 3.17–3.22: the DH frame n_c that carries mass c (the frame of the nearest joint below it).
MASS_FRAME = {1: 2, 2: 3, 3: 6, 4: 9, 5: 10, 6: 12}

#: Short body names used in models and reports (right-foot support; for left support "support"/"free" swap sides).
MASS_BODY = {1: "support_tibia", 2: "support_femur", 3: "torso", 4: "free_femur", 5: "free_tibia", 6: "free_foot"}


@dataclass(frozen=True, eq=False)
class LumpedMass:
    """One of the six lumped masses of the thesis model (eqs. 3.17–3.22), in SI units.

    ``com_b`` is ^b l_c (m) and ``inertia_b`` is I_c (kg·m², about the CoM), both in axes parallel to the world frame
    when the robot is at q = 0 (Tables 3.8 and 3.10), for right-foot support. Eq. 3.15 rotates them into the DH frame
    ``frame`` (see :func:`naodyn.models.dh.mass_in_frame`).
    """

    index: int
    name: str
    frame: int
    mass: float
    com_b: NDArray[np.float64] = field(repr=False)
    inertia_b: NDArray[np.float64] = field(repr=False)


def _lumped_mass(c: int) -> LumpedMass:
    grams, _ = TABLE_3_9_PRINTED_G[c]
    return LumpedMass(
        index=c,
        name=MASS_BODY[c],
        frame=MASS_FRAME[c],
        mass=grams * G,
        com_b=np.array(TABLE_3_8_PRINTED_MM[c]) * MM,
        inertia_b=np.diag(TABLE_3_10_PRINTED[c]),
    )


#: The six lumped masses m1 … m6 for right-foot support, SI units (total 3.32666 kg).
LUMPED_MASSES: tuple[LumpedMass, ...] = tuple(_lumped_mass(c) for c in range(1, 7))
