"""A design file that cannot be read as one: every command that reads a design exits 2 with one
line naming the file and the problem, no traceback, and writes nothing. Also the inline lists
``simulate --points/--via`` take (they read no file)."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import pytest
from typer.testing import CliRunner

from conftest import DESIGNS
from laminate.app.cli import app
from laminate.design.yamlio import MAX_DESIGN_BYTES

runner = CliRunner()

# How each command that reads a design is given one (and told where to write, where it writes).
COMMANDS = {
    "build": lambda design, out: ["build", design, "-o", out],
    "check": lambda design, out: ["check", design],
    "view": lambda design, out: ["view", design, "--seconds", "0"],
    "simulate": lambda design, out: ["simulate", design, "-o", out],
    "reproduce": lambda design, out: ["reproduce", "--quick", "--design", design, "-o", out],
    "design-joint": lambda design, out: ["design-joint", "--angle-range", "30", "--torque", "1", "--pressure", "35",
                                         "--max-width", "12", "--design", design],
}


def _binary(p: Path) -> None:
    p.write_bytes(b"\x00\x01\x02")


def _latin1(p: Path) -> None:
    p.write_bytes("name: tête\n".encode("latin-1"))


def _control(p: Path) -> None:
    p.write_bytes(b"name: a\x01b\n")


def _directory(p: Path) -> None:
    p.mkdir()


def _dangling(p: Path) -> None:
    p.symlink_to(p.parent / "nowhere.yaml")


def _loop(p: Path) -> None:
    p.symlink_to(p)


def _empty(p: Path) -> None:
    p.write_bytes(b"")


def _huge(p: Path) -> None:
    with p.open("wb") as f:  # 100 MB, sparse: costs no disk
        f.truncate(100_000_000)


def _fifo(p: Path) -> None:
    os.mkfifo(p)


KINDS = {
    "binary": (_binary, "is a binary file"),
    "not UTF-8": (_latin1, "is not UTF-8 text (byte 0xea)"),
    "control character": (_control, "unacceptable character #x0001"),
    "a directory": (_directory, "is a folder, not a design file"),
    "missing": (None, "file not found"),
    "dangling symlink": (_dangling, "is a broken symbolic link"),
    "looping symlink": (_loop, "is a symbolic link loop"),
    "empty": (_empty, "the file is empty"),
    "100 MB": (_huge, "is 100 MB, too large: a design file is at most 4 MB"),
    "a named pipe": (_fifo, "is not a regular file"),
}


def check_one_line(result, path: Path, says: str) -> None:
    assert result.exit_code == 2, result.output
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    text = result.output
    assert "Traceback" not in text
    assert text.startswith("error: ") and text.count("\n") == 1, f"one line: {text!r}"
    assert str(path) in text, "the message names the file"
    assert says in text, f"{says!r} not in {text!r}"


@pytest.mark.parametrize("command", list(COMMANDS))
@pytest.mark.parametrize("kind", list(KINDS))
def test_a_file_that_is_not_a_design_exits_2_in_one_line(kind, command, tmp_path, monkeypatch):
    make, says = KINDS[kind]
    path = tmp_path / "design.yaml"
    if make is not None:
        make(path)
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    result = runner.invoke(app, COMMANDS[command](str(path), str(tmp_path / "out")))
    check_one_line(result, path, says)
    if kind in ("binary", "not UTF-8", "control character"):  # these name the line too
        assert f"{path}:1:" in result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == before, "nothing is written"


def test_the_size_limit_is_a_named_constant_and_a_design_near_it_is_read(tmp_path):
    # a large but honest file: a valid design padded with a comment to just under the limit
    text = (DESIGNS / "single_joint.yaml").read_text()
    path = tmp_path / "padded.yaml"
    path.write_text(text + "#" + "x" * (MAX_DESIGN_BYTES - len(text.encode()) - 2) + "\n")
    assert path.stat().st_size == MAX_DESIGN_BYTES
    assert runner.invoke(app, ["check", str(path), "--json"]).exit_code == 0
    with path.open("a") as f:
        f.write("#\n")
    check_one_line(runner.invoke(app, ["check", str(path)]), path, "too large")


def test_a_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.yaml"
    path.write_bytes(b"\xef\xbb\xbf" + (DESIGNS / "single_joint.yaml").read_bytes())
    assert runner.invoke(app, ["check", str(path), "--json"]).exit_code == 0


def _invoke_without_privileges(args: list[str]) -> tuple[int, str]:
    """Run the command as user 'nobody' when this process is root (who may read any file): in a
    forked child that drops its effective uid. Everything the command imports lazily must be
    imported already, so the caller runs it once first."""
    if os.geteuid() != 0:
        result = runner.invoke(app, args)
        return result.exit_code, result.output
    if not hasattr(os, "fork"):
        pytest.skip("running as root without fork: cannot read a file as another user")
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        try:
            os.close(read_end)
            os.setegid(65534)
            os.seteuid(65534)
            result = runner.invoke(app, args)
            os.write(write_end, json.dumps([result.exit_code, result.output]).encode())
        finally:
            os._exit(0)
    os.close(write_end)
    with os.fdopen(read_end, "rb") as f:
        data = f.read()
    os.waitpid(pid, 0)
    code, output = json.loads(data)
    return code, output


@pytest.mark.parametrize("command", list(COMMANDS))
def test_an_unreadable_file_exits_2_in_one_line(command):
    folder = Path(tempfile.mkdtemp(prefix="laminate-unreadable-"))  # reachable by 'nobody'
    try:
        folder.chmod(0o755)
        path = folder / "design.yaml"
        path.write_text((DESIGNS / "single_joint.yaml").read_text())
        out = str(folder / "out")
        path.chmod(0o000)
        # as root the file is readable: this first run imports what the command needs
        (folder / "empty.yaml").write_text("")
        runner.invoke(app, COMMANDS[command](str(folder / "empty.yaml"), out))
        code, output = _invoke_without_privileges(COMMANDS[command](str(path), out))
        assert code == 2, output
        assert output.startswith("error: ") and output.count("\n") == 1 and "Traceback" not in output
        assert f"{path}: permission denied" in output
        assert not (folder / "out").exists()
    finally:
        for p in folder.iterdir():
            p.chmod(0o644)
        for p in folder.iterdir():
            p.unlink()
        folder.rmdir()


ARM = str(DESIGNS / "manipulator_3dof.yaml")


@pytest.mark.parametrize("args, says", [
    (["--task", "points", "--points", "1,2"], "--points: each entry needs 3 numbers, '1,2' has 2"),
    (["--task", "points", "--points", "a,b,c"], "--points: 'a,b,c' is not a comma-separated list of numbers"),
    (["--task", "points", "--points", "1,,3"], "--points: '1,,3' is not a comma-separated list of numbers"),
    (["--task", "points", "--points", "1,2,inf"], "--points: values must be finite"),
    (["--task", "points", "--points", "1,2,nan"], "--points: values must be finite"),
    (["--task", "points", "--points", ";;"], "--points"),
    (["--task", "via", "--via", "10,20"], "--via: each entry needs 3 numbers"),
    (["--task", "via", "--via", "10,x,20"], "--via: '10,x,20' is not a comma-separated list of numbers"),
    (["--task", "via", "--via", "1e999,0,0"], "--via: values must be finite"),
])
def test_malformed_points_and_via_lists_exit_2_in_one_line(args, says, tmp_path):
    result = runner.invoke(app, ["simulate", ARM, *args, "--duration", "0.5", "-o", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    assert result.output.startswith("error: ") and result.output.count("\n") == 1, repr(result.output)
    assert says in result.output
    assert not (tmp_path / "out").exists()
