"""The laminate in 3-D: every layer extruded at its height in the stack, grouped per link.

Each link carries the prisms of :func:`kinematics.robot.inertia.link_solids` (its share of every layer
and of the sensor packages, split at the joint axis lines), so the meshes and the inertias are the
same solids. Meshes are in the link's own frame (:attr:`Chain.link_placements`), in metres, so
they move with their joint. Each prism's caps are triangulated by manifold3d
(:func:`manifold3d.triangulate`, on the polygon's own vertices) and joined by a wall of two
triangles per edge: a closed, consistently wound volume, the same construction trimesh's
``extrude_polygon`` makes, without importing trimesh (~0.4 s, most of it scipy.spatial).

Pouches are drawn as well, for the eye only (no mass): over each pouch interior, on its face, a
shallow frustum of ``POUCH_LENS_HEIGHT_FRACTION`` of the pouch length, split at the axis line
like the film under it.
"""

from __future__ import annotations

from dataclasses import dataclass

import manifold3d
import numpy as np
import pinocchio as pin
import shapely
from shapely.geometry import Polygon

from kinematics.robot.chain import Chain
from kinematics.robot.inertia import M_PER_MM, Solid, link_solids, stack_faces_m
from laminate.layout.base.shapes import polygons
from laminate.layout.layers.paths import Laminate

# The pouch "lens": a slightly inflated pouch for display. A real pouch rounds up to about
# length/pi at full inflation (Niiyama 2015); a tenth of its length reads as "a pouch" without
# hiding the links.
POUCH_LENS_HEIGHT_FRACTION = 0.1
# The lens's top face as a fraction of its base, in each direction: a pillow-like frustum.
POUCH_LENS_TOP_SCALE = 0.6
POUCH_LENS_COLOUR = "#d62728"
# Display opacity per role: the TPU film is translucent and the transfer adhesive nearly clear,
# so the FR4 links show through them as they do on the bench.
OPACITY = {"pouch": 0.35, "adhesive": 0.2, "rigid": 1.0, "sensor": 1.0, "lens": 0.8}

STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attributes", "<u2")])
"""One triangle of a binary STL: its unit normal, its three corners, an unused attribute word."""


@dataclass(frozen=True, eq=False)
class TriangleMesh:
    """A triangle mesh: ``vertices`` (N x 3, m) and ``faces`` (M x 3 vertex indices, counter-clockwise
    seen from outside). Arrays are never modified in place: every operation returns a new mesh."""

    vertices: np.ndarray
    faces: np.ndarray

    @property
    def bounds(self) -> np.ndarray:
        """[[min x, y, z], [max x, y, z]], m."""
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    def transformed(self, homogeneous: np.ndarray) -> TriangleMesh:
        """The mesh moved by a rigid 4 x 4 transform. (einsum, not ``@``: a tall matrix product
        wakes OpenBLAS's thread pool, whose spinning threads then cost more CPU than the product.)"""
        return TriangleMesh(np.einsum("ij,nj->ni", homogeneous[:3, :3], self.vertices) + homogeneous[:3, 3], self.faces)

    def translated(self, offset: tuple[float, float, float]) -> TriangleMesh:
        return TriangleMesh(self.vertices + np.asarray(offset, dtype=float), self.faces)

    def face_normals(self) -> np.ndarray:
        """Unit outward normal of every face (zero for a degenerate one)."""
        corners = self.vertices[self.faces]
        normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        length = np.linalg.norm(normal, axis=1, keepdims=True)
        return np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)

    def stl_bytes(self) -> bytes:
        """The mesh as a binary STL: an 80-byte header of zeros, the triangle count, one
        :data:`STL_RECORD` per face (float32, as the format stores them)."""
        records = np.zeros(len(self.faces), dtype=STL_RECORD)
        records["normal"] = self.face_normals()
        records["vertices"] = self.vertices[self.faces]
        return bytes(80) + np.uint32(len(self.faces)).tobytes() + records.tobytes()


def concatenate(meshes: list[TriangleMesh]) -> TriangleMesh:
    """The meshes side by side in one (not fused)."""
    offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
    return TriangleMesh(np.concatenate([m.vertices for m in meshes]),
                        np.concatenate([m.faces + offset for m, offset in zip(meshes, offsets, strict=True)]))


@dataclass(frozen=True)
class LinkMesh:
    """One coloured piece of a link: a closed triangle mesh in the link frame, metres."""

    link: str
    name: str
    """layer name, ``sensor_<joint>_<face>`` or ``pouch_<joint>_<face>``"""
    mesh: TriangleMesh
    colour: str
    """#rrggbb"""
    role: str
    """pouch, adhesive, rigid, sensor, or lens (a pouch drawn inflated; no mass)"""
    opacity: float


def prism(polygon: Polygon, z_bottom: float, z_top: float, xy_scale: float = 1.0) -> TriangleMesh:
    """``polygon`` (with its holes; x and y times ``xy_scale``) extruded from ``z_bottom`` to
    ``z_top``: caps triangulated by manifold3d on the polygon's vertices, a wall quad (two
    triangles) on every ring edge."""
    polygon = shapely.geometry.polygon.orient(polygon, 1.0)  # exterior CCW, holes CW: the walls face out
    rings = [np.asarray(ring.coords)[:-1, :2] * xy_scale for ring in (polygon.exterior, *polygon.interiors)]
    flat = np.concatenate(rings)
    caps = np.asarray(manifold3d.triangulate(rings), dtype=np.int64)  # counter-clockwise, into ``flat``
    n = len(flat)
    starts = np.cumsum([0] + [len(r) for r in rings[:-1]])
    a = np.concatenate([start + np.arange(len(r)) for start, r in zip(starts, rings, strict=True)])
    b = np.concatenate([start + np.roll(np.arange(len(r)), -1) for start, r in zip(starts, rings, strict=True)])
    walls = np.concatenate([np.column_stack([a, b, b + n]), np.column_stack([a, b + n, a + n])])
    vertices = np.concatenate([np.column_stack([flat, np.full(n, z_bottom)]), np.column_stack([flat, np.full(n, z_top)])])
    faces = np.concatenate([caps[:, ::-1], caps + n, walls])
    return TriangleMesh(vertices, faces)


def solid_mesh(solid: Solid) -> TriangleMesh:
    """The prism of ``solid`` as a closed mesh in the fabrication frame, metres."""
    parts = [prism(p, solid.z_bottom_m, solid.z_top_m, M_PER_MM) for p in polygons(solid.region)]
    return concatenate(parts) if len(parts) > 1 else parts[0]


def _into_link(mesh: TriangleMesh, placement: pin.SE3) -> TriangleMesh:
    """``mesh`` (fabrication frame) in the link frame."""
    return mesh.transformed(placement.inverse().homogeneous)


def _from_manifold(solid: manifold3d.Manifold, scale: float) -> TriangleMesh:
    out = solid.to_mesh64()
    vertices = np.asarray(out.vert_properties, dtype=np.float64)[:, :3] * scale
    return TriangleMesh(vertices, np.asarray(out.tri_verts, dtype=np.int64))


def pouch_lenses(laminate: Laminate, chain: Chain) -> list[LinkMesh]:
    """Both faces' pouches of every joint, each split at its axis into a parent and a child half."""
    bottom_face, top_face = stack_faces_m(laminate.design)
    out: list[LinkMesh] = []
    for joint in laminate.linkage.joints:
        layout = laminate.layouts[joint.name]
        pouch = joint.spec.pouch
        s = [joint.to_local(c)[0] for c in layout.pouch_interior.exterior.coords]
        s0, s1 = min(s), max(s)
        height_mm = POUCH_LENS_HEIGHT_FRACTION * pouch.length_mm
        frustum = manifold3d.CrossSection.square((s1 - s0, pouch.length_mm), center=True).extrude(
            height_mm, scale_top=(POUCH_LENS_TOP_SCALE, POUCH_LENS_TOP_SCALE)
        )
        frustum = frustum.translate(((s0 + s1) / 2.0, 0.0, 0.0))
        child_half, parent_half = frustum.split_by_plane((0.0, 1.0, 0.0), 0.0)
        joint_world = chain.link_placements[joint.child]  # the joint frame: x axis, y normal, z up
        for face, z in (("top", top_face), ("bottom", bottom_face)):
            for link, half in ((joint.parent, parent_half), (joint.child, child_half)):
                piece = half if face == "top" else half.mirror((0.0, 0.0, 1.0))
                mesh = _from_manifold(piece, M_PER_MM).translated((0.0, 0.0, z)).transformed(joint_world.homogeneous)
                out.append(LinkMesh(
                    link, f"pouch_{joint.name}_{face}", _into_link(mesh, chain.link_placements[link]),
                    POUCH_LENS_COLOUR, "lens", OPACITY["lens"],
                ))
    return out


def link_meshes(laminate: Laminate, chain: Chain, lenses: bool = True,
                solids: dict[str, tuple[Solid, ...]] | None = None) -> dict[str, tuple[LinkMesh, ...]]:
    """Link name -> its coloured pieces (layers top to bottom, sensors, then pouch lenses).
    ``solids``: :func:`kinematics.robot.inertia.link_solids` of the laminate (made here when not given)."""
    out: dict[str, list[LinkMesh]] = {name: [] for name in chain.link_names}
    for link, link_pieces in (solids if solids is not None else link_solids(laminate)).items():
        placement = chain.link_placements[link]
        for solid in link_pieces:
            out[link].append(LinkMesh(
                link, solid.name, _into_link(solid_mesh(solid), placement), solid.colour, solid.role, OPACITY[solid.role]
            ))
    if lenses:
        for piece in pouch_lenses(laminate, chain):
            out[piece.link].append(piece)
    return {name: tuple(pieces) for name, pieces in out.items()}


def link_body_mesh(pieces: tuple[LinkMesh, ...]) -> TriangleMesh:
    """All the material of one link as one mesh (its closed prisms side by side, not fused)."""
    return concatenate([p.mesh for p in pieces if p.role != "lens"])
