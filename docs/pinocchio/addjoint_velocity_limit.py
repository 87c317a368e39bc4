"""P-3: ``Model.addJoint`` sets ``lowerVelocityLimit`` to +max_velocity (Pinocchio 4.1), so lower == upper > 0.

The URDF parser goes through ``addJoint``, so every parsed model has it too. naodyn's workaround:
``naodyn.models._fix_velocity_limits`` sets ``lowerVelocityLimit = -upperVelocityLimit`` after loading.

Exits 0 while Pinocchio behaves as documented in docs/pinocchio.md#P-3, 1 when it no longer does.
"""

import sys

import numpy as np
import pinocchio as pin

model = pin.Model()
one = np.ones(1)
model.addJoint(0, pin.JointModelRX(), pin.SE3.Identity(), "j1", 10 * one, 2 * one, -3 * one, 3 * one)
LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="2"/>'
URDF = f"""<robot name="one"><link name="a"/><link name="b"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{LIMIT}</joint></robot>"""
parsed = pin.buildModelFromXML(URDF)
print(
    f"pin {pin.__version__}: addJoint lower/upper = {model.lowerVelocityLimit}/{model.upperVelocityLimit}; "
    f"URDF lower/upper = {parsed.lowerVelocityLimit}/{parsed.upperVelocityLimit}"
)
if all(m.lowerVelocityLimit[0] == m.upperVelocityLimit[0] == 2.0 for m in (model, parsed)):
    print("P-3 reproduced: lowerVelocityLimit = +max_velocity")
    sys.exit(0)
sys.exit("P-3 no longer reproduces: revisit naodyn.models._fix_velocity_limits and docs/pinocchio.md#P-3")
