"""P-12: the constrained dynamics (``initConstraintDynamics`` / ``constraintDynamics``) refuse mimic models.

The same contact on the same chain works without the mimic joint and raises ``RuntimeError: This algorithm does
not support Joint Mimic type in the model.`` with it (already in ``initConstraintDynamics``). naodyn's workaround:
``naodyn.sim.wholebody`` loads ``nao-h25`` uncoupled (nv = 18) and keeps LHipYawPitch = RHipYawPitch as one more
holonomic constraint solved with the contacts.

Exits 0 while Pinocchio behaves as documented in docs/pinocchio.md#P-12, 1 when it no longer does.
"""

import sys

import numpy as np
import pinocchio as pin
from _chain import chain

full = chain(4)
mimic = pin.transformJointIntoMimic(full, 1, 2, -1.0, 0.0)
outcome = {}
for name, model in (("full", full), ("mimic", mimic)):
    data = model.createData()
    contact = pin.RigidConstraintModel(
        pin.ContactType.CONTACT_3D, model, model.njoints - 1, pin.SE3.Identity(), pin.LOCAL
    )
    cmodels, cdatas = [contact], [contact.createData()]
    q, zero = np.full(model.nq, 0.3), np.zeros(model.nv)
    try:
        pin.initConstraintDynamics(model, data, cmodels, cdatas)
        a = pin.constraintDynamics(
            model, data, q, zero, zero, cmodels, cdatas, pin.ProximalSettings(1e-12, 1e-12, 0, 1)
        )
        outcome[name] = "ok" if np.isfinite(a).all() else "non-finite"
    except RuntimeError as error:
        outcome[name] = "refused" if "does not support Joint Mimic" in str(error) else f"other error: {error}"
print(f"pin {pin.__version__}: constrained dynamics {outcome}")
if outcome == {"full": "ok", "mimic": "refused"}:
    print("P-12 reproduced: the constrained dynamics refuse mimic joints")
    sys.exit(0)
sys.exit("P-12 no longer reproduces: revisit naodyn.sim.wholebody (coupling constraint) and docs/pinocchio.md#P-12")
