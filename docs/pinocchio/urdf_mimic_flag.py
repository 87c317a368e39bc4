"""P-1c: a URDF ``<mimic>`` tag is ignored unless the parser is called with ``mimic=True`` (Pinocchio 4.1).

With the default ``mimic=False`` the mimicking joint silently stays independent (nq = nv = 2 here); with
``mimic=True`` it becomes a ``JointModelMimic`` (nq = nv = 1, nvExtended = 2). naodyn: ``naodyn.load``
passes ``mimic=bool(coupled)`` for ``nao-h25`` and builds the uncoupled twin with the default on purpose.

Exits 0 while Pinocchio behaves as documented in docs/pinocchio.md#P-1c, 1 when it no longer does.
"""

import sys

import pinocchio as pin

LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
URDF = f"""<robot name="two">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{LIMIT}</joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/>{LIMIT}
    <mimic joint="j1" multiplier="2" offset="0.1"/></joint>
</robot>"""

default = pin.buildModelFromXML(URDF)
honoured = pin.buildModelFromXML(URDF, mimic=True)
print(
    f"pin {pin.__version__}: default nq, nv = {default.nq}, {default.nv}; "
    f"mimic=True nq, nv, nvExtended = {honoured.nq}, {honoured.nv}, {honoured.nvExtended}"
)
if (default.nq, default.nv) == (2, 2) and (honoured.nq, honoured.nv, honoured.nvExtended) == (1, 1, 2):
    print("P-1c reproduced: <mimic> is honoured only with mimic=True")
    sys.exit(0)
sys.exit("P-1c no longer reproduces: revisit naodyn.load and docs/pinocchio.md#P-1c")
