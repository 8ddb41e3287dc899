"""One good build of the design as the page shows it: JSON for the panels, the 3-D scene as
meshcat's messages, and the pictures the page loads by name.

Everything comes from the build's own code: the pipeline's :class:`~laminate.app.pipeline.BuildContext`
(rules, chain, meshes made once), the preview drawing (:func:`export.preview.preview_canvas`, each
layer and process a group), ``check``'s joints report, the torque plot
(:func:`export.joints_plot.joints_canvas`), the workspace (:func:`kinematics.view.workspace_plot.workspace_canvas`)
and the viewer's scene (:func:`kinematics.view.viewer.scene_commands`). Only what the page shows is
made: no DXF, no fabrication sheet, no robot files (the Build button writes those); and what it
shows beside the drawing and the tables (the pictures, the 3-D scene and its posing) is made when the page asks,
after it has shown the rest.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from laminate.app.pipeline import BuildContext
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate
from laminate.layout.layers.paths import RELEASE_LAYER, Laminate, barb_hole_layers
from laminate.rules import RuleResult

SVG, PNG = "image/svg+xml", "image/png"
PICTURES = ("joints.svg", "workspace.png")
"""The pictures the page loads by name: the torque curves and the workspace (a PNG: its SVG of
thousands of dots is ten times the bytes)."""
SCENE, POSE = "scene", "pose"
"""The 3-D scene (meshcat's messages) and each joint's frame for posing it (JSON), made together
with it when the page asks (they need the robot chain, which the drawing and tables do not)."""
BOTTOM_SHADE = 0.55
"""Bottom-face layers are drawn in their material's colour darkened to this fraction, so a top
and a bottom layer of one material (the two pouch films) are told apart."""

T = TypeVar("T")


class View:
    """What the page shows of one design that loaded and laid out: the panels' JSON, made with
    the view, and the pictures and the 3-D scene, each made when the page first asks for it (after
    it has shown the rest), then kept. Safe to ask from several threads at once."""

    def __init__(self, state: dict[str, Any], context: BuildContext) -> None:
        self.state = state
        self.context = context
        self.made_s: dict[str, float] = {}
        """seconds each picture and the scene took to make"""
        self._made: dict[str, tuple[str, bytes]] = {}
        self._lock = threading.Lock()

    def file(self, name: str) -> tuple[str, bytes] | None:
        """(media type, bytes) of ``name`` (one of :data:`PICTURES`, or ``scene``), None for any other."""
        if name not in PICTURES and name not in (SCENE, POSE):
            return None
        with self._lock:
            if name not in self._made:
                self._made[name] = _timed(self.made_s, name, lambda: _make(self.context, name))
            return self._made[name]


def _timed(timings: dict[str, float], name: str, make: Callable[[], T]) -> T:
    start = time.perf_counter()
    value = make()
    timings[name] = round(time.perf_counter() - start, 4)
    return value


def shade(colour: str, fraction: float) -> str:
    """``#rrggbb`` with each channel scaled by ``fraction``."""
    return "#" + "".join(f"{round(int(colour[i:i + 2], 16) * fraction):02x}" for i in (1, 3, 5))


def layer_faces(laminate: Laminate) -> dict[str, str]:
    """Layer name -> ``top``, ``core`` or ``bottom``: the layers above the first rigid layer are
    on the top face, those below the last one on the bottom face; the release cut goes through."""
    layers = laminate.layers
    rigid = [i for i, layer in enumerate(layers) if layer.role == "rigid"] or [len(layers) // 2]
    faces = {layer.name: "top" if i < rigid[0] else "bottom" if i > rigid[-1] else "core" for i, layer in enumerate(layers)}
    faces[RELEASE_LAYER] = "core"
    for _, layer, holes in barb_hole_layers(laminate):
        faces[holes] = faces[layer]
    return faces


def face_colours(laminate: Laminate, faces: dict[str, str]) -> dict[str, str]:
    """The preview's colours (:func:`export.preview.layer_colours`), bottom-face ones darkened."""
    from export.preview import layer_colours

    return {name: shade(c, BOTTOM_SHADE) if faces.get(name) == "bottom" else c for name, c in layer_colours(laminate).items()}


def _layers(laminate: Laminate, faces: dict[str, str], colours: dict[str, str]) -> list[dict[str, Any]]:
    """Each ``<layer>_<process>`` group of the preview, in drawing order."""
    seen: dict[tuple[str, str], None] = {}
    for path in laminate.paths:
        if path.layer in colours:
            seen.setdefault((path.layer, path.process), None)
    return [{"group": f"{layer}_{process}", "layer": layer, "process": process, "face": faces.get(layer, "core"),
             "colour": colours[layer]} for layer, process in seen]


def _rules(results: tuple[RuleResult, ...]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Every rule's result, and every violation's marker in the order the preview draws them
    (the ``DRC`` group's polygons), each with its rule's message."""
    rules, markers = [], []
    for result in results:
        rules.append({**result.as_dict(), "markers": len(result.markers) if result.status == "fail" else 0})
        if result.status == "fail":
            for k, marker in enumerate(result.markers):
                c = marker.centroid
                markers.append({"rule": result.rule, "index": k, "message": result.message, "where": result.where,
                                "at_mm": [round(c.x, 3), round(c.y, 3)]})
    return rules, markers


def _make(context: BuildContext, name: str) -> tuple[str, bytes]:
    """One of the view's pictures, or its scene."""
    from export.joints_plot import joints_canvas
    from kinematics.view.workspace_plot import workspace_canvas
    from laminate.pneumatics.pumps import sustained_pressures_kpa

    if name == SCENE:
        return "application/octet-stream", scene_bytes(context)
    if name == POSE:
        from laminate.app.studio.posing import pose_data

        return "application/json", json.dumps(pose_data(context.chain)).encode()
    if name == "joints.svg":
        design = context.laminate.design
        return SVG, joints_canvas(design, None, sustained_pressures_kpa(design)).svg().encode()
    return PNG, workspace_canvas(context.laminate, context.chain).png()


def scene_bytes(context: BuildContext) -> bytes:
    """The viewer's scene of the design at rest, as length-prefixed meshcat messages."""
    from kinematics.view.viewer import packed_commands, scene_commands

    commands = scene_commands(context.laminate, context.chain, animate=False, meshes=context.meshes)
    return b"".join(len(m).to_bytes(4, "big") + m for m in packed_commands(commands))


def build_view(design_file: Path) -> View:
    """Load, lay out and draw ``design_file``. Raises :class:`~laminate.design.errors.DesignError`."""
    from export.preview import preview_canvas
    from laminate.app.joint_report import joints_report
    from laminate.pneumatics.pumps import sustained_pressures_kpa

    timings: dict[str, float] = {}
    design = _timed(timings, "load", lambda: load_design(design_file))
    context = BuildContext(_timed(timings, "layout", lambda: build_laminate(design)))
    laminate = context.laminate
    results = _timed(timings, "rules", lambda: context.rule_results)
    sustained = sustained_pressures_kpa(design)
    joints = _timed(timings, "joints", lambda: joints_report(design, sustained))
    faces = layer_faces(laminate)
    colours = face_colours(laminate, faces)
    svg = _timed(timings, "preview", lambda: preview_canvas(laminate, results, colours).svg())
    rules, markers = _rules(results)
    state = {
        "design": design.name, "file": str(design_file), "content_sha256": design.content_hash,
        "preview": {"svg": svg, "layers": _layers(laminate, faces, colours), "markers": markers},
        "rules": rules, "ok": not markers and all(r["status"] != "fail" for r in rules),
        "joints": joints, "sustained_pressure_kpa": sustained,
        "files": list(PICTURES), "timings_s": timings,
    }
    return View(state, context)
