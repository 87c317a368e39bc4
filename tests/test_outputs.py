"""Outputs are written whole or not at all (:mod:`naodyn.fileio.outputs`); a bad output path is refused before any work;
Ctrl-C and unexpected exceptions end the command with one line (exit 130 and 1)."""

from __future__ import annotations

import os
import stat
import time
from pathlib import Path

import numpy as np
import pytest

from naodyn import cli
from naodyn.errors import OutputNotWritable
from naodyn.fileio import outputs


def listing(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


# ------------------------------------------------------------------------------------------------------------------
# The writer
# ------------------------------------------------------------------------------------------------------------------


def test_a_file_is_replaced_whole_and_keeps_its_permissions(tmp_path):
    path = tmp_path / "a.json"
    path.write_text("old")
    path.chmod(0o640)
    assert outputs.write_text(path, "new") == path
    assert path.read_text() == "new" and stat.S_IMODE(path.stat().st_mode) == 0o640
    assert sorted(os.listdir(tmp_path)) == ["a.json"]
    fresh = outputs.write_text(tmp_path / "made" / "b.txt", "x")  # missing parent folders are made
    mask = os.umask(0)
    os.umask(mask)
    assert fresh.read_text() == "x" and stat.S_IMODE(fresh.stat().st_mode) == 0o666 & ~mask


@pytest.mark.parametrize("exception", [RuntimeError, KeyboardInterrupt])
def test_a_failed_file_leaves_the_old_one_and_no_temporary(tmp_path, exception):
    path = tmp_path / "a.npz"
    path.write_bytes(b"old")
    with pytest.raises(exception), outputs.atomic_file(path) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".npz" and tmp.name.startswith(".a.tmp-")
        tmp.write_bytes(b"half")
        raise exception
    assert listing(tmp_path) == {"a.npz": b"old"}
    with pytest.raises(exception), outputs.atomic_file(tmp_path / "new" / "deeper" / "b.csv") as tmp:
        raise exception
    assert listing(tmp_path) == {"a.npz": b"old"}  # the parent folders it made are gone too


def test_a_folder_is_swapped_in_whole(tmp_path):
    out = tmp_path / "run"
    with outputs.atomic_folder(out) as folder:
        assert folder.parent == tmp_path and folder.name.startswith(".run.tmp-") and not out.exists()
        (folder / "summary.json").write_text("1")
        (folder / "walk.html").write_text("<html>")
    assert listing(out) == {"summary.json": b"1", "walk.html": b"<html>"}
    with outputs.atomic_folder(out) as folder:
        (folder / "summary.json").write_text("2")
    assert listing(out) == {"summary.json": b"2"}  # nothing of the earlier run is left
    assert sorted(os.listdir(tmp_path)) == ["run"]


@pytest.mark.parametrize("exception", [RuntimeError, KeyboardInterrupt])
def test_a_failed_folder_leaves_the_old_one_and_no_temporary(tmp_path, exception):
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("old")
    with pytest.raises(exception), outputs.atomic_folder(out) as folder:
        (folder / "summary.json").write_text("new")
        raise exception
    assert listing(out) == {"summary.json": b"old"}
    assert sorted(os.listdir(tmp_path)) == ["run"]


def test_a_folder_that_became_someone_elses_meanwhile_is_not_replaced(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(OutputNotWritable, match="non-empty folder without a summary.json"):
        with outputs.atomic_folder(out) as folder:
            (folder / "summary.json").write_text("new")
            out.mkdir()
            (out / "thesis.tex").write_text("mine")
    assert listing(out) == {"thesis.tex": b"mine"}
    assert sorted(os.listdir(tmp_path)) == ["run"]


def test_bad_outputs_are_refused_with_the_path_and_why(tmp_path, monkeypatch):
    regular = tmp_path / "file"
    regular.write_text("x")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    cases = [
        (outputs.check_folder, regular, "it exists and is not a folder"),
        (outputs.check_folder, regular / "out", f"{regular} is a file, not a folder"),
        (outputs.check_folder, mine, "it is a non-empty folder without a summary.json, not the output of an earlier"),
        (outputs.check_file, tmp_path, "it is a folder; give a file name"),
        (outputs.check_file, regular / "a" / "b.json", f"{regular} is a file, not a folder"),
    ]
    for check, path, why in cases:
        with pytest.raises(OutputNotWritable) as info:
            check(path, "--out")
        assert str(info.value) == f"cannot write --out {path}: {why}" or why in str(info.value)
        assert str(info.value).startswith(f"cannot write --out {path}: ")
    monkeypatch.chdir(mine)
    with pytest.raises(OutputNotWritable, match="it is the current folder or holds it"):
        outputs.check_folder(".", "--out")
    (tmp_path / "empty").mkdir()
    assert outputs.check_folder(tmp_path / "empty") == tmp_path / "empty"  # an empty folder may be used
    assert listing(mine) == {"notes.txt": b"keep me"}


# ------------------------------------------------------------------------------------------------------------------
# The command line: bad outputs refused before any work
# ------------------------------------------------------------------------------------------------------------------


@pytest.fixture
def no_work(monkeypatch):
    """Make every simulation, derivation and recording fail loudly: a bad output must be refused before them."""
    from naodyn.dynamics.symbolic import crosscheck
    from naodyn.sim import result, run, wholebody

    def forbidden(*args, **kwargs):
        raise AssertionError("work started before the output was checked")

    for module, name in ((run, "simulate"), (wholebody, "run_whole_body"), (crosscheck, "check")):
        monkeypatch.setattr(module, name, forbidden)
    monkeypatch.setattr(result.Result, "load", forbidden)


def bad_outputs(tmp_path: Path) -> dict[str, Path]:
    regular = tmp_path / "file"
    regular.write_text("x")
    mine = tmp_path / "home"
    mine.mkdir(exist_ok=True)
    (mine / "thesis.tex").write_text("years of work")
    return {"a file": regular, "under a file": regular / "out", "not naodyn's": mine}


@pytest.mark.parametrize(
    "command,option,kinds",
    [
        (["walk", "--steps", "1", "--no-html"], "--out", ("a file", "under a file", "not naodyn's")),
        (["walk", "--steps", "1", "--model", "nao-h25"], "--out", ("under a file",)),
        (["export", "csv", "--gait", "table6.1"], "--out", ("under a file", "not naodyn's")),
        (["export", "naoqi", "--result", "r.npz"], "--out", ("under a file",)),
        (["view", "r.npz"], "--html", ("under a file", "not naodyn's")),
        (["check", "--states", "5"], "--json", ("under a file", "not naodyn's")),
    ],
)
def test_a_bad_output_is_refused_before_any_work(tmp_path, capsys, no_work, command, option, kinds):
    for kind in kinds:
        path = bad_outputs(tmp_path)[kind]
        start = time.perf_counter()
        assert cli.main([*command, option, str(path)]) == 2, kind
        assert time.perf_counter() - start < 3.0  # no simulation (no_work), no slow import
        err = capsys.readouterr().err
        assert err.startswith(f"naodyn: error: cannot write {option} {path}: ") and err.count("\n") == 1, err
    assert (tmp_path / "home" / "thesis.tex").read_text() == "years of work"
    assert sorted(os.listdir(tmp_path)) == ["file", "home"]


def test_an_interrupted_export_leaves_the_earlier_file(tmp_path, capsys, monkeypatch):
    """Ctrl-C while the table is being written: the earlier export stays as it was, no temporary file is left."""
    out = tmp_path / "walk.npz"
    assert cli.main(["export", "npz", "--gait", "table6.1", "--dt", "0.01", "--out", str(out)]) == 0
    before = listing(tmp_path)

    def interrupted(file, **arrays):
        file.write(b"PK\x03\x04 half a zip")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", interrupted)
    capsys.readouterr()
    assert cli.main(["export", "npz", "--gait", "table7.1", "--dt", "0.01", "--out", str(out)]) == 130
    assert capsys.readouterr().err == "naodyn: interrupted\n"
    assert listing(tmp_path) == before


# ------------------------------------------------------------------------------------------------------------------
# The command line: the last resort
# ------------------------------------------------------------------------------------------------------------------


def test_an_unexpected_exception_is_one_line_and_exit_1(capsys, monkeypatch):
    from naodyn.cli import info

    def broken(args):
        raise RuntimeError("the flux capacitor\nis empty")

    monkeypatch.setattr(info, "run", broken)
    assert cli.main(["info"]) == 1
    assert capsys.readouterr().err == (
        "naodyn: internal error: RuntimeError: the flux capacitor is empty; rerun with --debug for the traceback\n"
    )
    for argv in (["--debug", "info"], ["info", "--debug"]):
        assert cli.main(argv) == 1
        err = capsys.readouterr().err
        assert err.startswith("Traceback (most recent call last):") and "in broken" in err
        assert err.endswith("RuntimeError: the flux capacitor\nis empty\n") and "internal error" not in err


def test_errors_and_interrupts_stay_what_they_are(capsys, monkeypatch):
    """A naodyn error stays a one-line error (exit 2), with or without --debug; Ctrl-C is exit 130 in any command."""
    from naodyn.cli import info

    assert cli.main(["--debug", "info", "--model", "nao6"]) == 2
    assert capsys.readouterr().err.startswith("naodyn: error: unknown model 'nao6'")

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(info, "run", interrupted)
    assert cli.main(["info"]) == 130
    assert capsys.readouterr().err == "naodyn: interrupted\n"
