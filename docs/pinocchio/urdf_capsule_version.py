"""P-9: without ``<robot version="1.1">`` urdfdom cannot parse a ``<capsule>`` and the link's visuals are lost.

urdfdom prints "Could not parse visual element for Link [...]" on stderr; Pinocchio raises nothing and the
geometry model simply has fewer objects (here 0 instead of 2: the box beside the capsule goes too). naodyn:
``naodyn.models.urdfgen`` writes ``version="1.1"``; ``tests/test_urdf.py`` counts the shapes Pinocchio kept.

Exits 0 while Pinocchio behaves as documented in docs/pinocchio.md#P-9, 1 when it no longer does.
"""

import sys

import pinocchio as pin


def urdf(version: str) -> str:
    head = f'<robot name="shapes" version="{version}">' if version else '<robot name="shapes">'
    return (
        head + '<link name="a"><visual><geometry><capsule radius="0.1" length="0.2"/></geometry></visual>'
        '<visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual></link></robot>'
    )


counts = {}
for version in ("", "1.1"):
    model = pin.buildModelFromXML(urdf(version))
    counts[version or "none"] = pin.buildGeomFromUrdfString(model, urdf(version), pin.GeometryType.VISUAL).ngeoms
print(f"pin {pin.__version__}: visual objects kept by URDF version: {counts}")
if counts == {"none": 0, "1.1": 2}:
    print("P-9 reproduced: a capsule needs URDF version 1.1, and the failure is silent in Python")
    sys.exit(0)
sys.exit("P-9 no longer reproduces: revisit naodyn.models.urdfgen (URDF version) and docs/pinocchio.md#P-9")
