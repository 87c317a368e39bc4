"""P-1a: ``pin.aba``, ``pin.computeMinverse`` and the ABA/RNEA derivatives refuse mimic models (Pinocchio 4.1).

They raise ``RuntimeError: This algorithm does not support Joint Mimic type in the model.`` ``crba`` (first call,
see P-11), ``rnea``, ``nonLinearEffects`` and ``computeGeneralizedGravity`` accept mimic models. naodyn's
workaround: ``naodyn.dynamics.rigid_body.forward_dynamics`` solves M·a = τ − n(q, v) for coupled models.

Exits 0 while Pinocchio behaves as documented in docs/pinocchio.md#P-1a, 1 when it no longer does.
"""

import sys

import numpy as np
import pinocchio as pin
from _chain import coupled

_, mimic, _ = coupled(3)
data = mimic.createData()
q, v, tau = np.array([0.3, -0.2]), np.array([0.5, 0.7]), np.array([0.1, -0.1])
calls = {
    "aba": lambda: pin.aba(mimic, data, q, v, tau),
    "computeMinverse": lambda: pin.computeMinverse(mimic, data, q),
    "computeABADerivatives": lambda: pin.computeABADerivatives(mimic, data, q, v, tau),
    "computeRNEADerivatives": lambda: pin.computeRNEADerivatives(mimic, data, q, v, tau),
}
refused = []
for name, call in calls.items():
    try:
        call()
    except RuntimeError as error:
        if "does not support Joint Mimic" in str(error):
            refused.append(name)
accepted = [pin.rnea(mimic, data, q, v, tau), pin.nonLinearEffects(mimic, data, q, v)]
print(f"pin {pin.__version__}: refused on a mimic model: {refused}")
if refused == list(calls) and all(np.isfinite(x).all() for x in accepted):
    print("P-1a reproduced: aba, computeMinverse and the dynamics derivatives refuse mimic joints")
    sys.exit(0)
sys.exit("P-1a no longer reproduces: revisit naodyn.dynamics.rigid_body.forward_dynamics and docs/pinocchio.md#P-1a")
