"""Running ``laminate serve`` / ``laminate view`` for the tests: a child process on a free port
(``--port 0``), its URL read from its first line, stopped with Ctrl-C; and the system's Chromium
for playwright, which the browser tests need (a missing browser fails them, never skips)."""

from __future__ import annotations

import contextlib
import re
import shutil
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CHROMIUM_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
ARTIFACTS = REPO / "test-artifacts" / "studio"
"""Where the browser tests keep their screenshots (git-ignored)."""
STOP_TIMEOUT_S = 20.0


def chromium_path() -> str:
    """The system's Chromium, or the test fails saying how to install it."""
    for name in CHROMIUM_CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    pytest.fail("Chromium not found: the browser tests drive the system's Chromium (apt-get install chromium); "
                "they never skip")


def _url(proc: subprocess.Popen[str], label: str) -> str:
    assert proc.stdout is not None  # PIPE
    line = proc.stdout.readline()
    match = re.match(rf"{label}: (http://\S+)", line)
    if not match:
        proc.kill()
        _, err = proc.communicate()
        raise AssertionError(f"no {label} URL printed: {line!r}\n{err}")
    return match.group(1)


@contextlib.contextmanager
def served(command: str, design: Path, *args: str, cwd: Path | None = None) -> Iterator[tuple[str, subprocess.Popen[str]]]:
    """``laminate <command> DESIGN --port 0 ARGS`` running; yields (its URL, the process)."""
    proc = subprocess.Popen([sys.executable, "-m", "laminate", command, str(design), "--port", "0", *args],
                            cwd=cwd or REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        yield _url(proc, "studio" if command == "serve" else "viewer"), proc
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def artifact(name: str) -> Path:
    """A path for a screenshot kept after the test run."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS / name
