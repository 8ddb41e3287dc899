"""``-o DIR`` never destroys a user's files: a fresh, empty or previous-output folder is written,
anything else is refused (exit 2) naming what is there, ``--force`` writes beside it; every path
form works or fails cleanly, and nothing is left beside the target, even on Ctrl-C.

Most cases run :func:`laminate.app.cli.output.output_folder` with a small writer (fast); each command
that writes a folder (build, simulate, reproduce) is also run end to end.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from conftest import DESIGNS, REPO
from laminate.app.cli import app
from laminate.app.cli.output import MANIFEST_NAME, STAGING_MARKER, STAGING_PREFIX, output_folder, write_manifest
from laminate.design.spec import load_design

runner = CliRunner()
SINGLE = DESIGNS / "single_joint.yaml"
ARM = DESIGNS / "manipulator_3dof.yaml"


def tree(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (relative POSIX path) -> sha256; empty folders as ``name/``."""
    out = {}
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder).as_posix()
        if path.is_symlink():
            out[rel] = "-> " + os.readlink(path)
        elif path.is_file():
            out[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
        elif path.is_dir() and not any(path.iterdir()):
            out[rel + "/"] = ""
    return out


def user_files(folder: Path) -> dict[str, str]:
    """A user's work: a paper and a folder of figures."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "thesis.tex").write_text("\\documentclass{article}\n")
    (folder / "figs").mkdir(exist_ok=True)
    (folder / "figs" / "fig1.pdf").write_bytes(b"%PDF-1.4 mine")
    return tree(folder)


def write_output(folder: Path, files: dict[str, str], kind: str = "simulation") -> None:
    """What a command writes into its staging folder: some files and the manifest naming its kind."""
    for rel, text in files.items():
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        (folder / rel).write_text(text)
    write_manifest(folder, kind, load_design(SINGLE), "laminate test <single_joint.yaml>")  # type: ignore[arg-type]


def run(target: Path | str, files: dict[str, str], kind: str = "simulation", force: bool = False) -> None:
    with output_folder(target, kind, force) as folder:  # type: ignore[arg-type]
        write_output(folder, files, kind)


def refused(target: Path | str, capsys, kind: str = "simulation", force: bool = False,
            files: dict[str, str] | None = None) -> str:
    """Run into ``target``, expect exit 2, and return the one-line message."""
    with pytest.raises(typer.Exit) as exit_info:
        run(target, files or {"a.txt": "new"}, kind, force)
    assert exit_info.value.exit_code == 2
    message = capsys.readouterr().err
    assert message.startswith("error: ") and message.count("\n") == 1, message
    return message


def nothing_beside(parent: Path, expected: set[str]) -> None:
    assert {p.name for p in parent.iterdir()} == expected, "nothing is left beside the target"


# --- what may be written into ----------------------------------------------------------------


def test_a_new_folder_is_created_with_its_parents(tmp_path):
    run(tmp_path / "a" / "b" / "out", {"x.txt": "1", "sub/y.txt": "2"})
    out = tmp_path / "a" / "b" / "out"
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["kind"] == "simulation" and set(manifest["files"]) == {"x.txt", "sub/y.txt"}
    assert set(tree(out)) == {"x.txt", "sub/y.txt", MANIFEST_NAME}


def test_an_empty_folder_is_written_into(tmp_path):
    (tmp_path / "out").mkdir()
    run(tmp_path / "out", {"x.txt": "1"})
    assert set(tree(tmp_path / "out")) == {"x.txt", MANIFEST_NAME}


def test_a_previous_output_of_the_same_kind_is_replaced_and_its_stale_files_removed(tmp_path):
    out = tmp_path / "out"
    run(out, {"x.txt": "old", "meshes/link1.stl": "old mesh", "meshes/link2.stl": "old"})
    run(out, {"x.txt": "new", "meshes/arm.stl": "new mesh"})
    assert (out / "x.txt").read_text() == "new"
    assert set(tree(out)) == {"x.txt", "meshes/arm.stl", MANIFEST_NAME}
    nothing_beside(tmp_path, {"out"})


def test_a_users_files_survive_and_are_named(tmp_path, capsys):
    before = user_files(tmp_path / "proj")
    message = refused(tmp_path / "proj", capsys)
    assert "thesis.tex" in message and "figs/ (1 file)" in message and "--force" in message
    assert tree(tmp_path / "proj") == before
    nothing_beside(tmp_path, {"proj"})


def test_a_long_listing_is_cut_to_a_few_entries(tmp_path, capsys):
    (tmp_path / "many").mkdir()
    for i in range(12):
        (tmp_path / "many" / f"f{i:02d}.txt").write_text("x")
    message = refused(tmp_path / "many", capsys)
    assert "f00.txt" in message and "f04.txt" in message and "f05.txt" not in message and "and 7 more" in message


def test_a_user_file_inside_a_previous_output_blocks_the_replacement(tmp_path, capsys):
    out = tmp_path / "out"
    run(out, {"x.txt": "old"})
    (out / "notes.md").write_text("my notes")
    before = tree(out)
    message = refused(out, capsys)
    assert "notes.md" in message and "a previous laminate simulation" in message
    assert tree(out) == before


def test_a_file_changed_since_laminate_wrote_it_is_the_users(tmp_path, capsys):
    out = tmp_path / "out"
    run(out, {"x.txt": "old", "y.txt": "old"})
    (out / "x.txt").write_text("edited by hand")
    before = tree(out)
    assert "x.txt (changed since laminate wrote it)" in refused(out, capsys)
    assert tree(out) == before
    # even --force does not overwrite it; the message says what to move
    assert "x.txt" in refused(out, capsys, force=True, files={"x.txt": "new"})
    assert tree(out) == before


def test_another_kind_of_output_is_refused_even_with_force(tmp_path, capsys):
    out = tmp_path / "out"
    run(out, {"x.txt": "1"}, kind="build")
    before = tree(out)
    for force in (False, True):
        message = refused(out, capsys, kind="simulation", force=force)
        assert "holds a laminate build output, not a simulation" in message
    assert tree(out) == before


def test_a_build_manifest_without_a_kind_is_a_build(tmp_path, capsys):
    """Builds written before manifests named their kind are recognised as builds."""
    out = tmp_path / "out"
    run(out, {"x.txt": "1"}, kind="build")
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    del manifest["kind"]
    (out / MANIFEST_NAME).write_text(json.dumps(manifest))
    run(out, {"y.txt": "2"}, kind="build")
    assert set(tree(out)) == {"y.txt", MANIFEST_NAME}


# --- --force ---------------------------------------------------------------------------------


def test_force_writes_beside_the_users_files_and_never_deletes_them(tmp_path):
    proj = tmp_path / "proj"
    mine = user_files(proj)
    run(proj, {"x.txt": "1", "old.txt": "stale"}, force=True)
    run(proj, {"x.txt": "2"}, force=True)
    now = tree(proj)
    assert {k: now[k] for k in mine} == mine, "the user's files are untouched"
    assert set(now) == set(mine) | {"x.txt", MANIFEST_NAME}, "the previous run's stale file is removed"
    assert set(json.loads((proj / MANIFEST_NAME).read_text())["files"]) == {"x.txt"}


def test_force_does_not_overwrite_a_users_file_with_a_name_it_writes(tmp_path, capsys):
    proj = tmp_path / "proj"
    before = user_files(proj)
    message = refused(proj, capsys, force=True, files={"thesis.tex": "generated", "figs": "a file over a folder"})
    assert "thesis.tex" in message and "figs/" in message and "move them away" in message
    assert tree(proj) == before
    nothing_beside(tmp_path, {"proj"})


# --- every path form -------------------------------------------------------------------------


def test_dot_writes_into_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run(".", {"x.txt": "1"})
    run(".", {"x.txt": "2"})
    assert (tmp_path / "x.txt").read_text() == "2" and set(tree(tmp_path)) == {"x.txt", MANIFEST_NAME}
    assert Path.cwd() == tmp_path, "the current folder is written into, never replaced"


def test_dot_dot_and_a_non_empty_current_folder_are_refused_cleanly(tmp_path, monkeypatch, capsys):
    (tmp_path / "sub").mkdir()
    (tmp_path / "design.yaml").write_text("name: x\n")
    monkeypatch.chdir(tmp_path / "sub")
    message = refused("..", capsys)
    assert f".. ({tmp_path})" in message and "design.yaml" in message
    monkeypatch.chdir(tmp_path)
    assert "design.yaml" in refused(".", capsys)
    run(".", {"x.txt": "1"}, force=True)
    assert (tmp_path / "design.yaml").read_text() == "name: x\n"


@pytest.mark.parametrize("form", ["relative", "absolute", "trailing slash", "home-relative", "through a symlink"])
def test_path_forms(tmp_path, monkeypatch, form):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("HOME", str(tmp_path))
    real = tmp_path / "real"
    if form == "through a symlink":
        real.mkdir()
        (tmp_path / "link").symlink_to(real)
    target = {"relative": "real", "absolute": str(real), "trailing slash": "real/", "home-relative": "~/real",
              "through a symlink": "link"}[form]
    run(target, {"x.txt": "1"})
    assert (real / "x.txt").read_text() == "1"
    assert form != "through a symlink" or (tmp_path / "link").is_symlink(), "the link itself is kept"


@pytest.mark.parametrize("case, says", [
    ("a file", "is a file, not a folder"),
    ("a dangling symlink", "is a broken symbolic link"),
    ("a looping symlink", "is a symbolic link loop"),
    ("under a file", "Not a directory"),
])
def test_impossible_targets_exit_2(tmp_path, capsys, case, says):
    (tmp_path / "f").write_text("mine")
    if case == "a dangling symlink":
        (tmp_path / "t").symlink_to(tmp_path / "nowhere")
    if case == "a looping symlink":
        (tmp_path / "t").symlink_to(tmp_path / "t")
    target = {"a file": tmp_path / "f", "under a file": tmp_path / "f" / "out"}.get(case, tmp_path / "t")
    before = tree(tmp_path)
    assert says in refused(target, capsys)
    assert tree(tmp_path) == before


@contextlib.contextmanager
def unwritable(folder: Path):
    """``folder`` made unwritable, also for root (who ignores permission bits): immutable."""
    folder.mkdir(exist_ok=True)
    if os.geteuid() != 0:
        folder.chmod(0o555)
        try:
            yield
        finally:
            folder.chmod(0o755)
        return
    if (shutil.which("chattr") is None
            or subprocess.run(["chattr", "+i", str(folder)], capture_output=True, check=False).returncode):
        pytest.skip("running as root and chattr +i is not available here: no way to make a folder unwritable")
    try:
        yield
    finally:
        subprocess.run(["chattr", "-i", str(folder)], check=True)


@pytest.mark.parametrize("where", ["the folder", "its parent"])
def test_an_unwritable_folder_exits_2(tmp_path, capsys, where):
    locked = tmp_path / "locked"
    target = locked if where == "the folder" else locked / "out"
    with unwritable(locked):
        message = refused(target, capsys)
    assert str(target) in message and ("Permission denied" in message or "Operation not permitted" in message)
    assert tree(tmp_path) == {"locked/": ""}


def test_a_folder_on_another_filesystem(tmp_path):
    shm = Path("/dev/shm")
    if not shm.is_dir() or not os.access(shm, os.W_OK) or shm.stat().st_dev == tmp_path.stat().st_dev:
        pytest.skip("no writable /dev/shm on another filesystem than the test's folder")
    target = shm / f"laminate-test-{os.getpid()}" / "out"
    try:
        run(target, {"x.txt": "1"})
        run(target, {"x.txt": "2"})
        assert (target / "x.txt").read_text() == "2" and set(tree(target.parent)) == {"out/x.txt", f"out/{MANIFEST_NAME}"}
    finally:
        shutil.rmtree(target.parent, ignore_errors=True)


# --- nothing left behind ---------------------------------------------------------------------


@pytest.mark.parametrize("existing", [False, True])
def test_a_failure_leaves_nothing_and_the_old_output_intact(tmp_path, existing):
    out = tmp_path / "a" / "out"
    if existing:
        run(out, {"x.txt": "old"})
    before = tree(tmp_path)
    with pytest.raises(KeyboardInterrupt), output_folder(out, "simulation") as folder:
        (folder / "half.txt").write_text("partial")
        raise KeyboardInterrupt
    assert tree(tmp_path) == before
    assert existing or not (tmp_path / "a").exists(), "folders this run created are removed"


def test_a_killed_runs_staging_folder_is_cleaned_up(tmp_path):
    out = tmp_path / "out"
    run(out, {"x.txt": "1"})
    leftover = out / f"{STAGING_PREFIX}killed"
    (leftover / "output").mkdir(parents=True)
    (leftover / STAGING_MARKER).touch()
    run(out, {"x.txt": "2"})
    assert set(tree(out)) == {"x.txt", MANIFEST_NAME}


def test_ctrl_c_during_a_build_leaves_nothing(tmp_path):
    """A real process, interrupted once its staging folder exists."""
    target = tmp_path / "out" / "arm"
    proc = subprocess.Popen([sys.executable, "-m", "laminate", "build", str(ARM), "-o", str(target)], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if target.is_dir() and any(p.name.startswith(STAGING_PREFIX) for p in target.iterdir()):
            break
        time.sleep(0.005)
    if proc.poll() is not None:
        pytest.skip("the build finished before it could be interrupted")
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    assert proc.returncode != 0
    assert not (tmp_path / "out").exists(), "nothing beside or inside the target is left"


# --- each command that writes a folder -------------------------------------------------------

COMMANDS = {
    "build": ["build", str(SINGLE)],
    "simulate": ["simulate", str(SINGLE), "--duration", "0.5"],
    "reproduce": ["reproduce", "--quick", "--design", str(SINGLE)],
}
KINDS = {"build": "build", "simulate": "simulation", "reproduce": "reproduction"}


@pytest.mark.parametrize("command", list(COMMANDS))
def test_each_command_replaces_its_own_output_and_keeps_a_users_files(command, tmp_path):
    out = tmp_path / "out"
    first = runner.invoke(app, [*COMMANDS[command], "-o", str(out)])
    assert first.exit_code == 0, first.output
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["kind"] == KINDS[command]
    assert set(manifest["files"]) | {MANIFEST_NAME} == set(tree(out)), "the manifest lists every file"
    again = runner.invoke(app, [*COMMANDS[command], "--output", str(out)])
    assert again.exit_code == 0, again.output
    assert json.loads((out / MANIFEST_NAME).read_text()) == manifest, "deterministic, replaced in place"

    proj = tmp_path / "proj"
    mine = user_files(proj)
    res = runner.invoke(app, [*COMMANDS[command], "-o", str(proj)])
    assert res.exit_code == 2 and "thesis.tex" in res.stderr and "Traceback" not in res.output
    assert tree(proj) == mine
    res = runner.invoke(app, [*COMMANDS[command], "-o", str(proj), "--force"])
    assert res.exit_code == 0, res.output
    assert {k: v for k, v in tree(proj).items() if k in mine} == mine
    nothing_beside(tmp_path, {"out", "proj"})


def test_a_simulation_is_not_written_over_a_build(tmp_path):
    out = tmp_path / "b"
    assert runner.invoke(app, ["build", str(SINGLE), "-o", str(out)]).exit_code == 0
    before = tree(out)
    res = runner.invoke(app, ["simulate", str(SINGLE), "--duration", "0.5", "-o", str(out)])
    assert res.exit_code == 2 and "holds a laminate build output" in res.stderr
    assert tree(out) == before


def test_build_into_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["build", str(SINGLE), "-o", "."])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "manifest.json").is_file() and (tmp_path / "cut").is_dir()
    assert runner.invoke(app, ["build", str(ARM), "-o", "."]).exit_code == 0
    assert json.loads((tmp_path / "manifest.json").read_text())["design"] == "manipulator_3dof"
