"""laminate.forked: the work a build runs in a forked child (its cut files) is done, and waited
for, however the parent's own work ends; what it raises comes back to the parent."""

from __future__ import annotations

import os
import time

import pytest

import laminate.forked as forked
from laminate.forked import beside, can_fork

needs_fork = pytest.mark.skipif(not can_fork(), reason="no fork here (not Linux, or one CPU)")


def _slow_write(path, text: str = "done"):
    def work() -> None:
        time.sleep(0.2)  # still running when the parent's block ends
        path.write_text(text)
    return work


@needs_fork
def test_the_work_runs_in_another_process_and_is_finished_when_the_block_ends(tmp_path):
    out = tmp_path / "child.txt"
    with beside(lambda: out.write_text(str(os.getpid()))):
        pass
    assert int(out.read_text()) != os.getpid()
    with beside(_slow_write(tmp_path / "slow.txt")):
        assert not (tmp_path / "slow.txt").exists()
    assert (tmp_path / "slow.txt").read_text() == "done"


@needs_fork
def test_what_the_child_raises_is_raised_in_the_parent_with_its_traceback():
    def fails() -> None:
        raise ValueError("bad layer 'fr4'")

    with pytest.raises(ValueError, match="bad layer 'fr4'") as info:
        with beside(fails):
            pass
    assert "in the forked child process" in str(info.value.__cause__)
    assert "fails" in str(info.value.__cause__)  # the child's traceback names the function


@needs_fork
def test_an_exception_that_cannot_be_pickled_comes_back_as_a_runtime_error():
    class Local(Exception):  # a local class cannot be pickled
        pass

    def fails() -> None:
        raise Local("unpicklable")

    with pytest.raises(RuntimeError, match="Local: unpicklable"):
        with beside(fails):
            pass


@needs_fork
def test_a_failing_block_waits_for_the_child_and_raises_its_own_error(tmp_path):
    with pytest.raises(KeyError):
        with beside(_slow_write(tmp_path / "slow.txt")):
            raise KeyError("parent")
    assert (tmp_path / "slow.txt").read_text() == "done", "the child finished before the error left the block"


def test_without_fork_the_work_runs_here_first(tmp_path, monkeypatch):
    monkeypatch.setattr(forked.sys, "platform", "darwin")
    assert not can_fork()
    order = []
    with beside(lambda: order.append(("work", os.getpid()))):
        order.append(("block", os.getpid()))
    assert order == [("work", os.getpid()), ("block", os.getpid())]
    with pytest.raises(ValueError):
        with beside(lambda: int("x")):
            pytest.fail("the block does not run after the work failed")
