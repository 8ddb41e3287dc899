"""The studio (``laminate serve``) without a browser: what the page is sent, the failure banner,
the page's posing against Pinocchio, and what the server lets a request reach."""

from __future__ import annotations

import http.client
import json
import random
import re
import urllib.parse
from pathlib import Path

import numpy as np
import pytest
import yaml

from kinematics.robot.kinematics import link_placements
from kinematics.view.viewer import relative_placements, scene_paths
from laminate.app.studio.failure import failure_state
from laminate.app.studio.posing import pose_data
from laminate.app.studio.snapshot import build_view
from laminate.app.studio.state import Studio
from laminate.design.errors import DesignError
from laminate.rules import RULES
from random_designs import random_design_data
from studio_support import REPO, served

DESIGN = REPO / "designs" / "manipulator_3dof.yaml"
SECRET = "not-for-the-browser-7f3a"


def _copy(tmp_path: Path, text: str | None = None) -> Path:
    path = tmp_path / "design" / "arm.yaml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(text if text is not None else DESIGN.read_text(), encoding="utf-8")
    return path


def _groups(svg: str) -> list[str]:
    return re.findall(r'<g id="([^"]+)">', svg)


@pytest.mark.parametrize("seed", [3, 11])
def test_the_page_gets_every_layer_rule_joint_and_link_of_a_generated_design(tmp_path, seed):
    data = random_design_data(random.Random(seed), "chain")
    path = _copy(tmp_path, yaml.safe_dump(data))
    view = build_view(path)
    state = view.state
    groups = _groups(state["preview"]["svg"])
    layers = [layer["group"] for layer in state["preview"]["layers"]]
    assert layers and set(layers) == {g for g in groups if not g.startswith("DRC")}
    assert [r["rule"] for r in state["rules"]] == list(RULES)
    assert [j["name"] for j in state["joints"]] == [link["joint"]["name"] for link in data["linkage"]["chain"]["links"]]
    paths = scene_paths(view.context.chain)
    pose = view.file("pose")
    assert pose is not None
    assert [p["path"] for p in json.loads(pose[1])] == [paths[j.child] for j in view.context.chain.joints]
    torques, workspace = view.file("joints.svg"), view.file("workspace.png")
    assert torques is not None and torques[1].startswith(b"<?xml")
    assert workspace is not None and workspace[1].startswith(b"\x89PNG")
    assert view.file("preview.svg") is None and view.file("../arm.yaml") is None
    assert json.loads(json.dumps(state)) == state  # what the page is sent is plain JSON


def test_top_and_bottom_pouch_layers_are_told_apart():
    view = build_view(DESIGN)
    by_layer = {layer["layer"]: layer for layer in view.state["preview"]["layers"]}
    top, bottom = by_layer["pouch_top"], by_layer["pouch_bottom"]
    assert (top["face"], bottom["face"]) == ("top", "bottom")
    assert top["colour"] != bottom["colour"]
    svg = view.state["preview"]["svg"]
    for layer in (top, bottom):  # the drawing itself uses the page's colours
        assert re.search(rf'<g id="{layer["group"]}">\s*<g fill="none" stroke="{layer["colour"]}"', svg)


def test_each_violation_has_a_marker_in_the_preview_s_order(tmp_path):
    path = _copy(tmp_path, DESIGN.read_text().replace("gap_mm: 1.0", "gap_mm: 0.2", 1))
    state = build_view(path).state
    failed = [r for r in state["rules"] if r["status"] == "fail"]
    assert [r["rule"] for r in failed] == ["min_cut_feature"]
    markers = state["preview"]["markers"]
    assert len(markers) == failed[0]["markers"] > 0
    drc = re.search(r'<g id="DRC">(.*?)</g>\s*</g>', state["preview"]["svg"], re.S)
    assert drc and drc.group(1).count("<polygon") == len(markers)
    assert all(m["rule"] == "min_cut_feature" and "0.3 mm" in m["message"] for m in markers)


def test_a_layout_failure_names_file_line_and_field_and_draws_the_linkage(tmp_path):
    path = _copy(tmp_path, DESIGN.read_text().replace("width_mm: 34}", "width_mm: 12}"))
    with pytest.raises(DesignError) as caught:
        build_view(path)
    state = failure_state(path, caught.value)
    assert state["stage"] == "layout"
    (problem,) = state["problems"]
    assert problem["file"] == str(path) and problem["line"] == 9 and problem["field"] == "linkage"
    assert "widen the link" in problem["message"]
    assert state["svg"] is not None and 'id="failing"' in state["svg"] and "j1" in state["svg"]


def test_a_load_failure_has_its_line_and_no_drawing(tmp_path):
    path = _copy(tmp_path, DESIGN.read_text().replace("name: j1", "name: j1\n          widht_mm: 3"))
    studio = Studio(path)
    assert studio.refresh()
    assert studio.view is None and studio.failure is not None
    (problem,) = studio.failure["problems"]
    assert (problem["line"], problem["field"], studio.failure["svg"]) == (17, "linkage.chain.links[0].joint.widht_mm", None)
    assert not studio.refresh()  # the same bytes are not built again


def test_a_failure_keeps_the_last_good_view(tmp_path):
    path = _copy(tmp_path)
    studio = Studio(path)
    studio.refresh()
    good = studio.view
    path.write_text("name: [", encoding="utf-8")
    assert studio.refresh()
    state = studio.state()
    assert state["version"] == 2 and state["failure"]["stage"] == "load" and studio.view is good
    assert state["view"]["design"] == "manipulator_3dof"


@pytest.mark.parametrize("seed", [0, 5])
def test_the_page_s_pose_formula_is_forward_kinematics(seed):
    """``M0 · Rot(axis, q)`` of each joint (what studio.js computes) is the child link's placement
    in its parent at random configurations within the limits."""
    chain = build_view(DESIGN).context.chain
    rng = np.random.default_rng(seed)
    for _ in range(5):
        q = rng.uniform(chain.lower_rad, chain.upper_rad)
        relative = relative_placements(chain, link_placements(chain, q))
        for entry, joint in zip(pose_data(chain), chain.joints, strict=True):
            x, y, z = entry["axis"]
            angle = q[entry["q_index"]]
            k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
            turn = np.eye(4)
            turn[:3, :3] = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
            assert np.allclose(np.array(entry["m0"]) @ turn, relative[joint.child].homogeneous, atol=1e-9)


def _get(url: str, path: str) -> tuple[int, bytes]:
    """GET ``path`` exactly as written (no normalising of ``..`` or escapes)."""
    parts = urllib.parse.urlsplit(url)
    connection = http.client.HTTPConnection(parts.hostname or "", parts.port, timeout=30)
    try:
        connection.putrequest("GET", path, skip_accept_encoding=True)
        connection.endheaders()
        response = connection.getresponse()
        return response.status, response.read()
    finally:
        connection.close()


def _post(url: str, path: str, body: bytes, kind: str = "application/json") -> tuple[int, dict]:
    parts = urllib.parse.urlsplit(url)
    connection = http.client.HTTPConnection(parts.hostname or "", parts.port, timeout=300)
    try:
        connection.request("POST", path, body, {"content-type": kind})
        response = connection.getresponse()
        return response.status, json.loads(response.read() or b"null")
    finally:
        connection.close()


TRAVERSALS = [
    "/../secret.txt", "/assets/../design/secret.txt", "/assets/..%2f..%2fsecret.txt", "/assets/%2e%2e/%2e%2e/secret.txt",
    "/files/%2e%2e%2fsecret.txt", "/files/..%5csecret.txt", "/files/secret.txt", "/files/arm.yaml", "/files/link.svg",
    "/files//etc/passwd", "//etc/passwd", "/assets//etc/passwd", "/assets/index.html", "/assets/%2fetc%2fpasswd",
    "/files/%252e%252e%252fsecret.txt", "/assets/studio.js/../../secret.txt", "/design/secret.txt", "/secret.txt",
]


def test_no_request_path_reaches_another_file(tmp_path):
    path = _copy(tmp_path)
    (path.parent / "secret.txt").write_text(SECRET)
    (tmp_path / "secret.txt").write_text(SECRET)
    (path.parent / "link.svg").symlink_to(path.parent / "secret.txt")
    with served("serve", path, cwd=tmp_path) as (url, _):
        assert url.startswith("http://127.0.0.1:")
        for request in TRAVERSALS:
            status, body = _get(url, request)
            assert status == 404, (request, status)
            assert SECRET.encode() not in body and b"manipulator_3dof" not in body, request
        assert _get(url, "/files/scene")[0] == _get(url, "/files/pose")[0] == 404  # /api/scene, /api/pose
        for ok in ("/", "/assets/studio.js", "/assets/meshcat.js", "/files/workspace.png", "/files/joints.svg", "/api/state",
                   "/api/scene", "/api/pose"):
            assert _get(url, ok)[0] == 200, ok


def test_the_server_never_writes_the_design_and_builds_under_the_folder_rules(tmp_path):
    path = _copy(tmp_path)
    before = (path.read_bytes(), path.stat().st_mtime_ns)
    out = tmp_path / "built"
    with served("serve", path, "-o", str(out), cwd=tmp_path) as (url, _):
        assert _post(url, "/api/build", b"{}", "text/plain")[0] == 415  # JSON only: no cross-site form posts
        status, answer = _post(url, "/api/build", b"{}")
        assert status == 200 and answer["folder"] == str(out), answer
        manifest = json.loads((out / "manifest.json").read_text())
        assert manifest["kind"] == "build" and (out / "preview.svg").is_file()
        assert _post(url, "/api/build", b"{}")[0] == 200  # a previous build is replaced
        (out / "notes.txt").write_text("mine")
        status, answer = _post(url, "/api/build", b"{}")
        assert status == 409 and "not empty" in answer["error"] and "notes.txt" in answer["error"]
        assert (out / "notes.txt").read_text() == "mine"
        status, answer = _post(url, "/api/simulate", json.dumps({"task": "jump"}).encode())
        assert status == 400 and "task" in answer["error"]
    assert (path.read_bytes(), path.stat().st_mtime_ns) == before
    assert sorted(p.name for p in path.parent.iterdir()) == ["arm.yaml"]


# An address of RFC 5737's documentation range: not loopback, and no interface of this machine has
# it, so the test never listens where another machine could reach it.
NOT_LOOPBACK = "192.0.2.1"


def test_another_host_prints_a_warning(tmp_path):
    """A host other than loopback is warned about before anything listens; one that cannot be bound
    is refused in one line, exit 2."""
    import subprocess
    import sys

    path = _copy(tmp_path)
    done = subprocess.run([sys.executable, "-m", "laminate", "serve", str(path), "--host", NOT_LOOPBACK, "--port", "0",
                           "--seconds", "1"], cwd=tmp_path, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 2, done.stderr
    assert "warning:" in done.stderr and f"serving on {NOT_LOOPBACK}" in done.stderr
    assert f"--host {NOT_LOOPBACK}" in done.stderr and "cannot listen there" in done.stderr
    assert "Traceback" not in done.stderr


def test_serve_of_a_missing_design_exits_2(tmp_path):
    from typer.testing import CliRunner

    from laminate.app.cli import app

    result = CliRunner().invoke(app, ["serve", str(tmp_path / "nope.yaml"), "--port", "0"])
    assert result.exit_code == 2 and "file not found" in result.output


def test_the_studio_ships_its_assets():
    from laminate.app.studio.server import read_assets

    assets = read_assets()
    assert {"index.html", "studio.js", "studio.css", "meshcat.js"} <= set(assets)
    assert b"MeshCat" in assets["meshcat.js"][1] and b"/assets/studio.js" in assets["index.html"][1]


def test_the_build_button_writes_nothing_while_a_rule_fails(tmp_path):
    from laminate.app.cli.serve import folder_builder
    from laminate.app.studio.state import BuildRefused

    path = _copy(tmp_path, DESIGN.read_text().replace("gap_mm: 1.0", "gap_mm: 0.2", 1))
    out = tmp_path / "out"
    with pytest.raises(BuildRefused, match=r"1 design rule\(s\) fail \(min_cut_feature\); nothing written"):
        folder_builder(out, force=False)(build_view(path).context)
    assert not out.exists()
