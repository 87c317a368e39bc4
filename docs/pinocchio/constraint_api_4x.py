"""P-13: the Pinocchio 4 contact API that naodyn.sim.wholebody relies on.

* ``initConstraintDynamics(model, data, cmodels)`` (the Pinocchio 3 form) raises ``ArgumentError``; 4.x requires the
  constraint datas: ``initConstraintDynamics(model, data, cmodels, cdatas)``.
* The contact force is in each constraint data, ``cdata.contact_force`` (a ``pin.Force``, in the contact frame);
  ``data.contact_forces``, which the ``constraintDynamics`` docstring mentions, does not exist.

Exits 0 while Pinocchio behaves as documented in docs/pinocchio.md#P-13, 1 when it no longer does.
"""

import sys

import numpy as np
import pinocchio as pin
from _chain import chain

model = chain(4)
data = model.createData()
contact = pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, 4, pin.SE3.Identity(), pin.LOCAL)
cmodels, cdatas = [contact], [contact.createData()]
try:
    pin.initConstraintDynamics(model, data, cmodels)
    three_args = "accepted"
except Exception as error:  # Boost.Python.ArgumentError is not importable by name
    three_args = type(error).__name__
pin.initConstraintDynamics(model, data, cmodels, cdatas)
q, zero = np.full(4, 0.3), np.zeros(4)
pin.constraintDynamics(model, data, q, zero, zero, cmodels, cdatas, pin.ProximalSettings(1e-12, 1e-12, 0, 1))
force = cdatas[0].contact_force
print(
    f"pin {pin.__version__}: 3-argument init: {three_args}; contact force {force.linear} N; "
    f"data.contact_forces exists: {hasattr(data, 'contact_forces')}"
)
if three_args == "ArgumentError" and isinstance(force, pin.Force) and not hasattr(data, "contact_forces"):
    print("P-13 reproduced: 4.x init needs cdatas; forces are in cdata.contact_force")
    sys.exit(0)
sys.exit("P-13 no longer reproduces: revisit naodyn.sim.wholebody and docs/pinocchio.md#P-13")
