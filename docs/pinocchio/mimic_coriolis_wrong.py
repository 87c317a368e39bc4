"""P-1b: ``pin.computeCoriolisMatrix`` is silently wrong on a mimic model (Pinocchio 4.1).

On a mimic model C·v should equal n(q, v) − g(q) (``nonLinearEffects`` minus ``computeGeneralizedGravity``, both
right for mimic models) and Gᵀ·C_full(q_full, G·v)·G·v of the uncoupled chain. It equals neither, and no error or
warning is raised. naodyn's workaround: ``naodyn.dynamics.rigid_body.coriolis_matrix`` returns Gᵀ·C_full·G for
coupled models.

Exits 0 while Pinocchio behaves as documented in docs/pinocchio.md#P-1b, 1 when it no longer does.
"""

import sys

import numpy as np
import pinocchio as pin
from _chain import coupled, full_configuration

full, mimic, g = coupled(3)
q, v = np.array([0.3, -0.2]), np.array([0.5, 0.7])
data = mimic.createData()
cv = pin.computeCoriolisMatrix(mimic, data, q, v) @ v
n_minus_g = pin.nonLinearEffects(mimic, data, q, v) - pin.computeGeneralizedGravity(mimic, data, q)
projected = g.T @ pin.computeCoriolisMatrix(full, full.createData(), full_configuration(q), g @ v) @ g @ v
print(f"pin {pin.__version__}: C v = {cv}, n - g = {n_minus_g}, G^T C_full G v = {projected}")
if np.allclose(projected, n_minus_g, atol=1e-12) and np.abs(cv - n_minus_g).max() > 1e-4:
    print("P-1b reproduced: computeCoriolisMatrix on a mimic model disagrees with n - g, without an error")
    sys.exit(0)
sys.exit("P-1b no longer reproduces: revisit naodyn.dynamics.rigid_body.coriolis_matrix and docs/pinocchio.md#P-1b")
