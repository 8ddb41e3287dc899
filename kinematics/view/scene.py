"""meshcat's scene commands as plain data: the messages meshcat's viewer script decodes.

The standalone pages (``viewer.html``, ``simulation.html``) need only these messages and the
viewer script meshcat ships, not the meshcat Python package, which imports its server stack
(tornado, pyzmq, IPython: 0.1-0.15 s) when imported. Each function here returns exactly what the
matching meshcat object's ``lower()`` returns (``SetObject`` of a ``Mesh`` of a
``TriangularMeshGeometry`` with a ``MeshLambertMaterial``, of a ``Line``, ``SetTransform``,
``SetProperty``, ``SetAnimation``), in the same key order, so the packed bytes are meshcat's own
(``tests/test_viewer.py`` checks that against meshcat). :class:`Lowered` hands one to meshcat's
live ``Visualizer.window.send``. Object ids are derived from a key (the scene path), never random.
"""

from __future__ import annotations

import importlib.util
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import umsgpack

Command = dict[str, Any]

_UUID_NAMESPACE = uuid.UUID("6f1c2a4e-4b7d-4c38-9a4e-2f0e6d3b8a11")
_FLOAT32_ARRAY = ("Float32Array", 0x17)  # three.js typed arrays as meshcat's msgpack extension types
_UINT32_ARRAY = ("Uint32Array", 0x16)
_IDENTITY = [float(v) for v in np.eye(4).flatten()]


def scene_uuid(key: str) -> str:
    """A fixed id for the object named ``key`` (ids need only be unique within a scene)."""
    return str(uuid.uuid5(_UUID_NAMESPACE, key))


def _typed_array(rows: np.ndarray, kind: tuple[str, int]) -> dict[str, Any]:
    """meshcat's ``pack_numpy_array`` of the transposed ``rows`` (N x k): item size k, the
    values row after row."""
    name, code = kind
    return {"itemSize": rows.shape[1], "type": name, "array": umsgpack.Ext(code, rows.tobytes("C")), "normalized": False}


def _material(kind: str, key: str, colour: int, opacity: float, transparent: bool, linewidth: float,
              extra: dict[str, Any]) -> dict[str, Any]:
    return {
        "uuid": scene_uuid(key + "#material"), "type": kind, "color": colour, "reflectivity": 0.5, "side": 2,
        "transparent": transparent, "opacity": opacity, "linewidth": linewidth, "wireframe": False,
        "wireframeLinewidth": 1.0, "vertexColors": 0, **extra,
    }


def _set_object(path: str, key: str, kind: str, geometry: dict[str, Any], material: dict[str, Any]) -> Command:
    obj = {
        "metadata": {"version": 4.5, "type": "Object"},
        "geometries": [geometry],
        "materials": [material],
        "object": {"uuid": scene_uuid(key), "type": kind, "geometry": geometry["uuid"], "material": material["uuid"],
                   "matrix": list(_IDENTITY)},
    }
    return {"type": "set_object", "object": obj, "path": path}


def set_mesh(path: str, vertices: np.ndarray, faces: np.ndarray, colour: int, opacity: float = 1.0,
             extra: dict[str, Any] | None = None) -> Command:
    """A triangle mesh (vertices N x 3, m; faces M x 3) in a Lambert material of ``colour``
    (0xrrggbb); translucent when ``opacity`` < 1; ``extra`` material properties (three.js names).
    Its ids derive from ``path``."""
    key = path
    geometry = {
        "uuid": scene_uuid(key + "#geometry"), "type": "BufferGeometry",
        "data": {"attributes": {"position": _typed_array(np.asarray(vertices, dtype=np.float32), _FLOAT32_ARRAY)},
                 "index": _typed_array(np.asarray(faces, dtype=np.uint32), _UINT32_ARRAY)},
    }
    material = _material("MeshLambertMaterial", key, colour, opacity, opacity < 1.0, 1.0, extra or {})
    return _set_object(path, key, "Mesh", geometry, material)


def set_line(path: str, points: np.ndarray, colour: int, linewidth: float, key: str) -> Command:
    """A polyline through ``points`` (N x 3, m) in a basic line material."""
    geometry = {
        "uuid": scene_uuid(key + "#geometry"), "type": "BufferGeometry",
        "data": {"attributes": {"position": _typed_array(np.asarray(points, dtype=np.float32), _FLOAT32_ARRAY)}},
    }
    material = _material("LineBasicMaterial", key, colour, 1.0, False, linewidth, {})
    return _set_object(path, key, "Line", geometry, material)


def set_transform(path: str, matrix: np.ndarray) -> Command:
    """Place the object at ``path`` by a 4 x 4 homogeneous transform."""
    return {"type": "set_transform", "path": path, "matrix": np.asarray(matrix, dtype=float).T.flatten().tolist()}


def set_property(path: str, key: str, value: Any) -> Command:
    return {"type": "set_property", "path": path, "property": key.lower(), "value": value}


def set_animation(clips: dict[str, dict[str, tuple[str, list[int], list[list[float]]]]], fps: int,
                  play: bool = True, repetitions: float = 1) -> Command:
    """An animation: per object path, per property (``position``, ``quaternion``), its three.js
    value type, the frames of its keys and their values."""
    animations = [{
        "path": path,
        "clip": {"fps": fps, "name": "default", "tracks": [
            {"name": "." + name, "type": kind, "keys": [{"time": f, "value": v} for f, v in zip(frames, values, strict=True)]}
            for name, (kind, frames, values) in tracks.items()
        ]},
    } for path, tracks in clips.items()]
    return {"type": "set_animation", "animations": animations, "options": {"play": play, "repetitions": repetitions},
            "path": ""}


class Lowered:
    """A command in the form meshcat's ``ViewerWindow.send`` takes (anything with ``lower()``)."""

    __slots__ = ("command",)

    def __init__(self, command: Command) -> None:
        self.command = command

    def lower(self) -> Command:
        return self.command


def viewer_script() -> str:
    """meshcat's viewer (three.js and its command handling) as the package ships it, read without
    importing the package."""
    spec = importlib.util.find_spec("meshcat")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("meshcat is not installed: the standalone viewer embeds its viewer script")
    return (Path(next(iter(spec.submodule_search_locations))) / "viewer" / "dist" / "main.min.js").read_text(encoding="utf-8")
