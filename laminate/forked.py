"""Run one piece of work in a forked child process while this process does its own: how a build
writes its cut files on a second core (``laminate.pipeline``).

A forked child starts in a few milliseconds with this process's memory as it is (the laminate
already built, nothing to send), and ends with ``os._exit``: no interpreter teardown, no buffers
flushed twice. Only on Linux (where forking a process is the ordinary way to start one, and safe
for the libraries a build loads), with a second CPU to run on and no other thread in this
process (a fork copies only the calling thread); elsewhere the work runs here, first.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import sys
import threading
import traceback
from typing import Callable, Iterator


def can_fork() -> bool:
    """Whether :func:`beside` runs its work in a child process (see the module docstring)."""
    if not sys.platform.startswith("linux") or threading.active_count() > 1:
        return False
    return len(os.sched_getaffinity(0)) > 1


@contextlib.contextmanager
def beside(work: Callable[[], None]) -> Iterator[None]:
    """Run ``work()`` in a forked child while the with-block runs here. Leaving the block waits
    for the child, however the block ends (so nothing is still writing into a folder that is
    about to be removed); if the block succeeded, what ``work`` raised is raised here, with the
    child's traceback as its cause. Without :func:`can_fork`, ``work()`` runs here before the
    block."""
    if not can_fork():
        work()
        yield
        return
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(read)
        _child(work, write)  # never returns
    os.close(write)
    try:
        yield
    except BaseException:
        _collect(pid, read)
        raise
    failure = _collect(pid, read)
    if failure is not None:
        error, text = failure
        raise error from ChildProcessError(f"in the forked child process:\n{text}")


def _child(work: Callable[[], None], fd: int) -> None:
    code = 1
    try:
        try:
            work()
            code = 0
        except BaseException as err:  # noqa: BLE001 - every failure goes back to the parent
            with os.fdopen(fd, "wb") as pipe:
                pipe.write(_pickled(err, traceback.format_exc()))
    finally:
        os._exit(code)


def _pickled(err: BaseException, text: str) -> bytes:
    """The exception and its traceback text; an exception that does not survive pickling goes
    back as a RuntimeError with its message."""
    try:
        data = pickle.dumps((err, text))
        pickle.loads(data)
        return data
    except Exception:  # noqa: BLE001
        return pickle.dumps((RuntimeError(f"{type(err).__name__}: {err}"), text))


def _collect(pid: int, fd: int) -> tuple[BaseException, str] | None:
    """Wait for the child; what it raised (and its traceback), or None if it succeeded."""
    with os.fdopen(fd, "rb") as pipe:
        data = pipe.read()  # to the end first: a full pipe would block the child's exit
    _, status = os.waitpid(pid, 0)
    code = os.waitstatus_to_exitcode(status)
    if code == 0:
        return None
    if data:
        return pickle.loads(data)
    return RuntimeError(f"the forked child process ended with status {code}"), ""
