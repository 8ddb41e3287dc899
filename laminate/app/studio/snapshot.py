"""One good build of the design as the page shows it: JSON for the panels, the 3-D scene as
meshcat's messages, and the pictures the page loads by name.

Everything comes from the build's own code: the pipeline's :class:`~laminate.pipeline.BuildContext`
(rules, chain, meshes made once), the preview drawing (:func:`export.preview.preview_canvas`, each
layer and process a group), ``check``'s joints report, the torque plot
(:func:`export.joints_plot.joints_canvas`), the workspace (:func:`kinematics.view.workspace_plot.workspace_canvas`)
and the viewer's scene (:func:`kinematics.view.viewer.scene_commands`). Only what the page shows is
made: no DXF, no fabrication sheet, no robot files (the Build button writes those).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from laminate.geometry import RELEASE_LAYER, Laminate, barb_hole_layers, build_laminate
from laminate.pipeline import BuildContext
from laminate.rules import RuleResult
from laminate.spec import load_design

SVG = "image/svg+xml"
BOTTOM_SHADE = 0.55
"""Bottom-face layers are drawn in their material's colour darkened to this fraction, so a top
and a bottom layer of one material (the two pouch films) are told apart."""

T = TypeVar("T")


@dataclass(frozen=True)
class View:
    """What the page shows of one design that loaded and laid out."""

    state: dict[str, Any]
    """the panels' JSON"""
    scene: bytes
    """meshcat's messages, each preceded by its length (4 bytes, big-endian)"""
    files: dict[str, tuple[str, bytes]]
    """name -> (media type, bytes) of the pictures the page loads"""
    context: BuildContext = field(repr=False)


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


def _pictures(context: BuildContext, sustained: dict[str, float], timings: dict[str, float]) -> dict[str, tuple[str, bytes]]:
    from export.joints_plot import joints_canvas
    from kinematics.view.workspace_plot import workspace_canvas

    design = context.laminate.design
    torque = _timed(timings, "torque_curves", lambda: joints_canvas(design, None, sustained).svg())
    workspace = _timed(timings, "workspace", lambda: workspace_canvas(context.laminate, context.chain).svg())
    return {"joints.svg": (SVG, torque.encode()), "workspace.svg": (SVG, workspace.encode())}


def scene_bytes(context: BuildContext) -> bytes:
    """The viewer's scene of the design at rest, as length-prefixed meshcat messages."""
    from kinematics.view.viewer import packed_commands, scene_commands

    commands = scene_commands(context.laminate, context.chain, animate=False, meshes=context.meshes)
    return b"".join(len(m).to_bytes(4, "big") + m for m in packed_commands(commands))


def build_view(design_file: Path) -> View:
    """Load, lay out and draw ``design_file``. Raises :class:`~laminate.errors.DesignError`."""
    from export.preview import preview_canvas
    from laminate.app.studio.posing import pose_data
    from laminate.joint_report import joints_report
    from laminate.pumps import sustained_pressures_kpa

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
    files = _pictures(context, sustained, timings)
    scene = _timed(timings, "scene", lambda: scene_bytes(context))
    state = {
        "design": design.name, "file": str(design_file), "content_sha256": design.content_hash,
        "preview": {"svg": svg, "layers": _layers(laminate, faces, colours), "markers": markers},
        "rules": rules, "ok": not markers and all(r["status"] != "fail" for r in rules),
        "joints": joints, "sustained_pressure_kpa": sustained,
        "pose": _timed(timings, "pose", lambda: pose_data(context.chain)),
        "files": sorted(files), "timings_s": timings,
    }
    return View(state, scene, files, context)
