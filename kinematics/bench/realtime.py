"""Real-time scheduling for the bench's processes (Linux ``SCHED_RR``), on request.

A real board samples on its own clock whatever the host does; the emulator and the host loop
share the host's CPUs with everything else on it, and on a busy machine both wait for a core
for milliseconds at a time, which the loop sees as link delay. Round-robin real-time priority
(what ``chrt -r`` gives) keeps that wait short. Both processes spend most of their time blocked
on the link, so they take little from the rest. It needs root or CAP_SYS_NICE; without it the
run goes on at normal priority and says so.
"""

from __future__ import annotations

import os

RT_PRIORITY = 20  # of 1-99: above ordinary work, below the kernel's own real-time threads


def request_realtime(thread_ids: tuple[int, ...] = (0,), priority: int = RT_PRIORITY) -> str | None:
    """Put these threads (Linux thread ids; 0: the calling one, and the threads it starts
    afterwards) on SCHED_RR; a warning if not. Never before a busy wait: a thread spinning at
    real-time priority takes its core from everything else."""
    if not hasattr(os, "sched_setscheduler"):
        return "real-time scheduling is not available on this system; running at normal priority"
    try:
        for tid in thread_ids:
            os.sched_setscheduler(tid, os.SCHED_RR, os.sched_param(priority))
    except PermissionError:
        return "real-time scheduling needs root or CAP_SYS_NICE; running at normal priority"
    return None


def leave_realtime() -> None:
    """Back to normal scheduling (for the work after the loop: a plot at real-time priority
    would take a core from an emulator or another bench)."""
    if hasattr(os, "sched_setscheduler") and os.sched_getscheduler(0) != os.SCHED_OTHER:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
