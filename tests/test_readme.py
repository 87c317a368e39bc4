"""The README's promises: its two commands are what CI runs, its Python example runs, and the versions its figures
were measured with (constraints.txt) lie inside the ranges pyproject.toml supports."""

from __future__ import annotations

import re

import tomllib
from conftest import REPO
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version


def readme_blocks(language: str) -> list[str]:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def test_ci_runs_the_readme_test_command():
    commands = [
        line for block in readme_blocks("bash") for line in block.splitlines() if line.startswith("python3 -m venv")
    ]
    assert len(commands) == 2, commands
    main_job, tests = commands
    assert "naodyn info" in main_job or "naodyn walk" in main_job
    assert "pytest" in tests
    ci = (REPO / ".ci" / "run").read_text(encoding="utf-8")
    assert tests in ci.splitlines()


def test_python_example_runs(capsys):
    (example,) = readme_blocks("python")
    exec(compile(example, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "1.746" in out and "RAnkleRoll" in out


def constraint_pins(text: str) -> dict[str, Version]:
    """The ``name==version`` lines of a constraints file, by canonical name (comments and blank lines skipped)."""
    pins = {}
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            assert version, f"constraints.txt: {line!r} is not NAME==VERSION"
            pins[canonicalize_name(name)] = Version(version)
    return pins


def range_violations(requirements: list[str], pins: dict[str, Version], required: bool) -> list[str]:
    """Each requirement whose pinned version lies outside its range, or (``required``) that has no pin."""
    found = []
    for line in requirements:
        requirement = Requirement(line)
        if requirement.marker is not None and not requirement.marker.evaluate():
            continue
        pin = pins.get(canonicalize_name(requirement.name))
        if pin is None:
            found += [f"{requirement.name} is not pinned"] if required else []
        elif not requirement.specifier.contains(pin, prereleases=True):
            found.append(f"{requirement.name}=={pin} is outside {requirement.specifier}")
    return found


def test_constraints_lie_inside_the_supported_ranges():
    project = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    pins = constraint_pins((REPO / "constraints.txt").read_text(encoding="utf-8"))
    assert range_violations(project["dependencies"], pins, required=True) == []
    assert range_violations(project["optional-dependencies"]["test"], pins, required=False) == []
    # every range is bounded above (at the next major release, pyproject.toml says why)
    unbounded = [
        r
        for r in project["dependencies"] + project["optional-dependencies"]["test"]
        if not any(s.operator in ("<", "~=", "==") for s in Requirement(r).specifier)
    ]
    assert unbounded == []
    # the other direction: a pin outside its range, and a missing pin, are found
    assert range_violations(["numpy>=1.24,<3"], {"numpy": Version("3.0")}, True) == ["numpy==3.0 is outside <3,>=1.24"]
    assert range_violations(["numpy>=1.24,<3"], {}, True) == ["numpy is not pinned"]


def test_readme_names_the_versions_of_its_figures():
    pins = constraint_pins((REPO / "constraints.txt").read_text(encoding="utf-8"))
    text = (REPO / "README.md").read_text(encoding="utf-8")
    versions = text[text.index("### Versions") :].split("\n## ", 1)[0]
    assert "constraints.txt" in versions
    for name, label in (("pin", "Pinocchio"), ("mujoco", "MuJoCo"), ("numpy", "NumPy")):
        assert f"{label} {pins[name]}" in versions, (label, pins[name])
