"""The README's promises: its two commands are what CI runs, and its Python example runs."""

from __future__ import annotations

import re

from conftest import REPO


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
