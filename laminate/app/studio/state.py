"""The studio's state: the last good view of the design, the current failure if any, and the
pages listening for updates. One :class:`Studio` per server, no module-level state.

Builds run one at a time in a worker thread (:meth:`Studio.refresh`), so the event loop keeps
serving; a save that lands during a build is picked up by the next one, which reads the file as
it is then.
"""

from __future__ import annotations

import asyncio
import hashlib
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from laminate.app.pipeline import BuildContext
from laminate.app.studio.failure import failure_state
from laminate.app.studio.snapshot import View, build_view
from laminate.design.errors import DesignError
from laminate.design.yamlio import MAX_DESIGN_BYTES

Builder = Callable[[BuildContext], str]
"""Writes the build of a context into the output folder and says where (the Build button); raises
:class:`BuildRefused` with the reason when the folder rules refuse it."""

WATCH_STEP_MS = 20
"""watchfiles' wait for more changes before it reports a save, ms (its default is 50)."""


class BuildRefused(Exception):
    """The output folder rules refused the Build button's folder; the message says why."""


def _digest(path: Path) -> str | None:
    """The file's sha256; None for what is not a regular file of at most a design's size (a pipe
    would block the read: loading it says what is wrong) or cannot be read."""
    try:
        if not path.is_file() or path.stat().st_size > MAX_DESIGN_BYTES:
            return None
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


class Studio:
    """One design file's studio: what the page shows and who is listening."""

    def __init__(self, design_file: Path, builder: Builder | None = None, mode: str = "studio") -> None:
        self.design_file = design_file
        self.builder = builder
        self.mode = mode
        self.version = 0
        self.view: View | None = None
        self.failure: dict[str, Any] | None = None
        self.simulation_files: dict[str, tuple[str, bytes]] = {}
        self.updated_at = 0.0
        self.build_cpu_s = 0.0
        """CPU time of the last rebuild, s (its thread's: what it costs on an idle machine)"""
        self._digest: str | None = None
        self._listeners: set[asyncio.Queue[int]] = set()
        self._build_lock = asyncio.Lock()
        self._run_lock = asyncio.Lock()

    def refresh(self) -> bool:
        """Rebuild from the file as it is now; False when its bytes have not changed."""
        digest = _digest(self.design_file)
        if digest is not None and digest == self._digest:
            return False
        self._digest = digest
        cpu = time.thread_time()
        try:
            view = build_view(self.design_file)
        except DesignError as err:
            self.failure = failure_state(self.design_file, err)
        else:
            self.view, self.failure = view, None
            self.simulation_files = {}  # of the design as it was
        self.build_cpu_s = time.thread_time() - cpu
        self.version += 1
        self.updated_at = time.time()
        return True

    def file(self, name: str) -> tuple[str, bytes] | None:
        """(media type, bytes) of one of the design's outputs the page may load, None for any other
        name; made on first request (call it from a worker thread)."""
        if name in self.simulation_files:
            return self.simulation_files[name]
        return self.view.file(name) if self.view is not None else None

    def state(self) -> dict[str, Any]:
        """The page's JSON: the last good view's panels, the failure (or null) and the version."""
        view = self.view
        return {"version": self.version, "mode": self.mode, "file": str(self.design_file), "updated_at": self.updated_at,
                "build_cpu_s": self.build_cpu_s, "view": view.state if view else None,
                "made_s": dict(view.made_s) if view else {}, "failure": self.failure, "can_build": self.builder is not None}

    # --- updates -------------------------------------------------------------------------------

    async def update(self) -> None:
        """Rebuild (in a worker thread) and tell every listening page when something changed."""
        async with self._build_lock:
            changed = await asyncio.to_thread(self.refresh)
        if changed:
            for queue in list(self._listeners):
                queue.put_nowait(self.version)

    async def watch(self) -> None:
        """Follow the design file's folder (an editor may save by replacing the file) until cancelled."""
        from watchfiles import awatch

        name = self.design_file.name
        async for _ in awatch(self.design_file.resolve().parent, watch_filter=lambda _, path: Path(path).name == name,
                              step=WATCH_STEP_MS):
            await self.update()

    def listen(self) -> asyncio.Queue[int]:
        queue: asyncio.Queue[int] = asyncio.Queue()
        self._listeners.add(queue)
        return queue

    def unlisten(self, queue: asyncio.Queue[int]) -> None:
        self._listeners.discard(queue)

    # --- the panel's actions -------------------------------------------------------------------

    async def simulate(self, options: dict[str, Any]) -> dict[str, Any]:
        """Run the simulate panel's job on the last good view (one run at a time)."""
        from laminate.app.studio.simulation import SimulationInputError, run_simulation

        if self.view is None:
            raise SimulationInputError("the design has not loaded yet: fix it first (see the banner)")
        laminate = self.view.context.laminate
        async with self._run_lock:
            result, files = await asyncio.to_thread(run_simulation, laminate, options)
        self.simulation_files = files
        return result

    async def build(self) -> str:
        """The Build button: write the current design's outputs (not a failing one's)."""
        if self.builder is None:
            raise BuildRefused("this server was started without a build folder")
        if self.view is None or self.failure is not None:
            raise BuildRefused("the design does not load or lay out: fix it first (see the banner)")
        async with self._run_lock:
            return await asyncio.to_thread(self.builder, self.view.context)
