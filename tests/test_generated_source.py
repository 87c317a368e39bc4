"""No text from a model, a file or a user reaches the Python source the symbolic cache compiles (issue 19 §1).

The chain's name comes from a URDF's ``<robot name>`` (through ``pinocchio_chain``); a newline in it used to end the
comment that named the chain at the top of the generated source, and the rest of the name ran — with empty builtins,
yet able to reach ``os`` through ``object.__subclasses__()``. The name is carried as data (the model's ``name``, the
cache entry's JSON ``chain``), never as source text.
"""

from __future__ import annotations

import ast
from pathlib import Path
from xml.sax.saxutils import quoteattr

import pinocchio as pin
import pytest

from naodyn.dynamics.symbolic import cache as lagrange_cache
from naodyn.dynamics.symbolic import crosscheck, generated, serial_chain


def payloads(marker: Path) -> dict[str, str]:
    """Chain names that, written into generated source, would create the folder ``marker``."""
    target = repr(str(marker))
    return {
        "import": f"x\nimport os; os.mkdir({target})\n#",
        "subclasses": (
            "x\n[c for c in ().__class__.__base__.__subclasses__() if c.__name__ == '_wrap_close'][0]"
            f".__init__.__globals__['mkdir']({target})\n#"
        ),
        "one line": f"x'''\"\"\" ; __import__('os').mkdir({target}) #",
    }


def two_joint_urdf(name: str) -> str:
    """A URDF of two revolute joints, each carrying one body, named ``name`` (escaped as XML, newlines kept). Two
    joints, not one: a single joint's C(θ, θ̇) is zero, which the cache's relative check cannot compare."""
    return f"""<?xml version="1.0"?>
<robot name={quoteattr(name, {chr(10): "&#10;", chr(13): "&#13;"})}>
  <link name="base"/>
  <link name="upper">
    <inertial><origin xyz="0.1 0.02 0" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
  </link>
  <link name="lower">
    <inertial><origin xyz="0.05 0 0.01" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.006"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0" rpy="0.3 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="upper"/><child link="lower"/><origin xyz="0.2 0 0" rpy="0 0.4 0"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
</robot>
"""


@pytest.mark.parametrize("kind", ["import", "subclasses", "one line"])
def test_a_planted_robot_name_runs_nothing_and_the_model_still_works(tmp_path, monkeypatch, kind):
    marker = tmp_path / "PWNED"
    name = payloads(marker)[kind]
    model = pin.buildModelFromXML(two_joint_urdf(name))
    assert model.name == name  # the URDF carried the name, newlines and all, to Pinocchio's model
    monkeypatch.setenv("NAODYN_CACHE_DIR", str(tmp_path / "cache"))
    chain = serial_chain.pinocchio_chain(model)
    built = lagrange_cache.load(chain)  # derived and compiled, the entry written
    loaded = lagrange_cache.load(chain)  # read back from the entry and compiled again
    assert not marker.exists()
    assert not built.loaded_from_cache and loaded.loaded_from_cache
    for symbolic in (built, loaded):
        assert symbolic.name == name  # carried as data
        assert name not in symbolic.source and "\n#" not in symbolic.source
        tree = ast.parse(symbolic.source)  # the functions of naodyn's own vocabulary, nothing else
        assert [type(node) for node in tree.body] == [ast.FunctionDef] * len(generated.FUNCTIONS)
        assert [node.name for node in tree.body] == list(generated.FUNCTIONS)
        errors = crosscheck.compare(symbolic, pin.RobotWrapper(model), crosscheck.random_states(20, 2, seed=7))
        # M, C, G and tau against Pinocchio (crba, rnea), at test_lagrange's engine-against-Pinocchio tolerance
        for quantity, e in errors.items():
            assert e.worst_relative <= 1e-9, quantity
    assert not marker.exists()


def test_generated_source_names_only_naodyn_identifiers():
    """Function and argument names are naodyn's: one that is not an identifier (or is a keyword) is refused."""
    model = lagrange_cache.load(serial_chain.pinocchio_chain(pin.buildModelFromXML(two_joint_urdf("plain"))))
    assert model.source.splitlines()[0] == generated.HEADER
    family = lagrange_cache.family(serial_chain.pinocchio_chain(pin.buildModelFromXML(two_joint_urdf("plain"))))
    tau = family.functions["tau"]
    for bad in ("tau\nimport os", "import", "tau(): pass\n#", ""):
        with pytest.raises(Exception, match="bad function name"):
            tau.source(bad, generated.SIGNATURES["tau"])
