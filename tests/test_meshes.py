"""The 3-D laminate: closed layer prisms at their stack heights, per link, coloured by material."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from kinematics.robot.chain import build_chain
from kinematics.robot.inertia import layer_heights_m, stack_faces_m
from kinematics.robot.meshes import link_meshes
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate

DESIGNS = Path(__file__).resolve().parents[1] / "designs"


@pytest.fixture(scope="module")
def scene():
    laminate = build_laminate(load_design(DESIGNS / "manipulator_3dof.yaml"))
    chain = build_chain(laminate)
    return laminate, chain, link_meshes(laminate, chain)


def _world(piece, chain):
    return piece.mesh.transformed(chain.link_placements[piece.link].homogeneous)


def _trimesh(piece):
    """The piece read by trimesh, an independent check of closure, winding and volume."""
    return trimesh.Trimesh(piece.mesh.vertices, piece.mesh.faces, process=False)


def test_every_layer_of_every_link_is_a_closed_prism_at_its_height(scene):
    laminate, chain, meshes = scene
    design = laminate.design
    heights = layer_heights_m(design)
    assert set(meshes) == set(chain.link_names)
    for link, pieces in meshes.items():
        layers = [p for p in pieces if p.name in heights]
        assert [p.name for p in layers] == [layer.name for layer in design.layers], link
        for piece in pieces:
            mesh = _trimesh(piece)
            assert mesh.is_watertight and mesh.is_winding_consistent, (link, piece.name)
            assert mesh.volume > 0
        for piece in layers:
            world = _world(piece, chain)
            z0, z1 = heights[piece.name]
            assert np.allclose(world.bounds[:, 2], [z0, z1], atol=1e-12), (link, piece.name)
            layer = next(s for s in design.layers if s.name == piece.name)
            assert piece.colour == design.material_of(layer).colour
            assert abs(z1 - z0 - layer.thickness_mm * layer.plies * 1e-3) < 1e-15


def test_mesh_volumes_carry_the_chain_mass(scene):
    laminate, chain, meshes = scene
    design = laminate.design
    density = {layer.name: design.material_of(layer).density_kg_m3 for layer in design.layers}
    for link, pieces in meshes.items():
        mass = 0.0
        for piece in pieces:
            if piece.role == "lens":
                continue
            if piece.role == "sensor":
                joint = piece.name.split("_")[1]
                rho = design.sensor_of(laminate.linkage.joint(joint).spec).density_kg_m3
            else:
                rho = density[piece.name]
            mass += _trimesh(piece).volume * rho
        assert abs(mass / chain.link_masses_kg[link] - 1) < 1e-9, link


def test_rigid_piece_matches_the_cut_link(scene):
    laminate, chain, meshes = scene
    rigid = next(layer.name for layer in laminate.design.layers if layer.role == "rigid")
    for link, pieces in meshes.items():
        fr4 = _world(next(p for p in pieces if p.name == rigid), chain)
        minx, miny, maxx, maxy = laminate.linkage.link(link).polygon.bounds
        assert np.allclose(fr4.bounds[:, :2], np.array([[minx, miny], [maxx, maxy]]) * 1e-3, atol=1e-12)


def test_pouches_are_drawn_over_their_interiors_on_both_faces(scene):
    laminate, chain, meshes = scene
    bottom, top = stack_faces_m(laminate.design)
    for joint in laminate.linkage.joints:
        interior = laminate.layouts[joint.name].pouch_interior
        minx, miny, maxx, maxy = (np.array(interior.bounds) * 1e-3)
        for face in ("top", "bottom"):
            halves = [p for ps in meshes.values() for p in ps if p.name == f"pouch_{joint.name}_{face}"]
            assert sorted(p.link for p in halves) == sorted([joint.parent, joint.child])
            for half in halves:
                world = _world(half, chain)
                lo, hi = world.bounds
                assert lo[0] >= minx - 1e-9 and hi[0] <= maxx + 1e-9 and lo[1] >= miny - 1e-9 and hi[1] <= maxy + 1e-9
                if face == "top":
                    assert abs(lo[2] - top) < 1e-12 and hi[2] > top
                else:
                    assert abs(hi[2] - bottom) < 1e-12 and lo[2] < bottom
                assert half.colour != laminate.design.material_of(laminate.design.layers[0]).colour

