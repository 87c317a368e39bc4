"""P-11: ``pin.crba`` on a mimic model drifts when called again with the same ``Data`` (Pinocchio 4.1).

The first call is right (it equals Gᵀ·M_full·G of the uncoupled chain); every further call with the same ``Data``
adds the same error again. A fresh ``Data`` gives the right matrix again. naodyn's workaround:
``naodyn.dynamics.rigid_body.mass_matrix`` forms Gᵀ·M_full·G on the uncoupled twin for coupled models.

Exits 0 while Pinocchio behaves as documented in docs/pinocchio.md#P-11, 1 when it no longer does.
"""

import sys

import numpy as np
import pinocchio as pin
from _chain import coupled, full_configuration

full, mimic, g = coupled(3)
q = np.array([0.3, -0.2])
data = mimic.createData()
calls = [pin.crba(mimic, data, q).copy() for _ in range(4)]
right = g.T @ pin.crba(full, full.createData(), full_configuration(q)) @ g

errors = [float(np.abs(m - right).max()) for m in calls]
fresh = float(np.abs(pin.crba(mimic, mimic.createData(), q) - right).max())
print(f"pin {pin.__version__}: |M_k - G^T M_full G| over 4 calls on one Data = {errors}; fresh Data: {fresh:.1e}")
steps = np.diff(errors)
if errors[0] < 1e-12 and fresh < 1e-12 and errors[-1] > 1e-6 and np.allclose(steps, steps[0], rtol=1e-6):
    print("P-11 reproduced: crba on a mimic model drifts by a constant amount per call on the same Data")
    sys.exit(0)
sys.exit("P-11 no longer reproduces: revisit naodyn.dynamics.rigid_body.mass_matrix and docs/pinocchio.md#P-11")
