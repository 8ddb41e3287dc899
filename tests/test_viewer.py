"""The meshcat views: the standalone viewer.html (decoded, and rendered in headless Chromium) and
the live viewer's server, which must listen on 127.0.0.1 only."""

from __future__ import annotations

import base64
import itertools
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import umsgpack
from PIL import Image

from kinematics.robot.chain import build_chain
from kinematics.robot.kinematics import link_placements
from kinematics.view.viewer import frames_per_sweep, standalone_html, write_viewer_html
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate

ROOT = Path(__file__).resolve().parents[1]
DESIGN = ROOT / "designs" / "manipulator_3dof.yaml"
CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "chromium", "chromium-browser", "google-chrome")


@pytest.fixture(scope="module")
def built():
    laminate = build_laminate(load_design(DESIGN))
    chain = build_chain(laminate)
    return laminate, chain, standalone_html(laminate, chain)


def _commands(html: str) -> list[dict]:
    blobs = re.findall(r'^"([A-Za-z0-9+/=]+)",?$', html, flags=re.M)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_viewer_html_is_standalone_and_deterministic(built, tmp_path):
    laminate, _, html = built
    write_viewer_html(laminate, tmp_path)
    assert (tmp_path / "viewer.html").read_text(encoding="utf-8") == html
    assert standalone_html(laminate) == html  # a fresh build gives the same bytes
    assert "MeshCat.Viewer" in html
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=", html)  # nothing fetched


def test_scene_commands_are_meshcat_s_own_messages(built):
    """kinematics.view.scene builds meshcat's messages without importing meshcat: the same data,
    packed, as meshcat's own command objects lower to, for every kind the views send."""
    import math

    from meshcat import geometry as g
    from meshcat.animation import Animation, AnimationClip, AnimationTrack
    from meshcat.commands import SetAnimation, SetObject, SetProperty, SetTransform
    from meshcat.path import Path as ScenePath

    from kinematics.view import scene
    from kinematics.view.viewer import _packed

    _, chain, _ = built

    def meshcat_bytes(command) -> bytes:  # meshcat's own packing of its own lowering
        return umsgpack.packb(command.lower())

    def with_ids(obj, key):
        obj.geometry.uuid, obj.material.uuid, obj.uuid = (scene.scene_uuid(key + k) for k in ("#geometry", "#material", ""))
        return obj

    rng = np.random.default_rng(0)
    vertices, faces = rng.normal(size=(7, 3)), rng.integers(0, 7, size=(5, 3))
    path = "/meshcat/laminate/base/fr4"
    for opacity in (1.0, 0.35):
        extra = {"flatShading": True} | ({"depthWrite": False} if opacity < 1 else {})
        material = g.MeshLambertMaterial(color=0xC8B560, opacity=opacity, transparent=opacity < 1, **extra)
        theirs = SetObject(with_ids(g.Mesh(g.TriangularMeshGeometry(vertices, faces), material), path),
                           path=ScenePath(tuple(path.split("/")[1:])))
        ours = scene.set_mesh(path, vertices, faces, 0xC8B560, opacity, extra)
        assert _packed(ours) == meshcat_bytes(theirs)
    points = rng.normal(size=(9, 3)).astype(np.float32)
    line = with_ids(g.Line(g.PointsGeometry(points.T), g.LineBasicMaterial(color=0x1F77B4, linewidth=2)), "desired_path")
    assert _packed(scene.set_line("/meshcat/laminate/desired_path", points, 0x1F77B4, 2, "desired_path")) == \
        meshcat_bytes(SetObject(line, path=ScenePath(("meshcat", "laminate", "desired_path"))))
    pose = chain.link_placements[chain.link_names[-1]].homogeneous
    laminate_path = ScenePath(("meshcat", "laminate"))
    assert _packed(scene.set_transform("/meshcat/laminate", pose)) == meshcat_bytes(SetTransform(pose, laminate_path))
    grid = ScenePath(("Grid",))
    assert _packed(scene.set_property("/Grid", "visible", False)) == meshcat_bytes(SetProperty("visible", False, grid))
    frames, values = [0, 3, 9], [[0.0, 0.1, 0.2], [0.5, 0.5, 0.5], [1.0, 2.0, 3.0]]
    clip = AnimationClip(fps=30)
    clip.tracks["position"] = AnimationTrack("position", "vector3", frames, values)
    animation = Animation(default_framerate=30)
    animation.clips[ScenePath(("meshcat", "laminate", "link1"))] = clip
    ours = scene.set_animation({"/meshcat/laminate/link1": {"position": ("vector3", frames, values)}}, 30, True, math.inf)
    assert _packed(ours) == meshcat_bytes(SetAnimation(animation, play=True, repetitions=math.inf))


def _quaternion(r: np.ndarray) -> np.ndarray:
    """A rotation matrix's unit quaternion in three.js order (x, y, z, w)."""
    w = np.sqrt(max(0.0, 1 + np.trace(r))) / 2
    return np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1], 4 * w * w]) / (4 * w)


def test_viewer_html_draws_every_link_and_sweeps_every_joint_to_its_limits(built):
    laminate, chain, html = built
    commands = _commands(html)
    parents = {j.child: j.parent for j in chain.joints}
    objects = [c["path"] for c in commands if c["type"] == "set_object" and c["path"].startswith("/meshcat/laminate/")]
    pieces = [p for p in objects if p.rsplit("/", 1)[1].startswith("@")]
    assert {p.split("/")[-2] for p in pieces} == set(chain.link_names)
    for path in pieces:  # each link's group sits in its parent's: /meshcat/laminate/base/.../parent/link/@piece
        groups = path.split("/")[3:-1]
        assert groups[0] == chain.link_names[0]
        assert all(parents[child] == parent for parent, child in itertools.pairwise(groups))
    colours = {c["object"]["materials"][0]["color"] for c in commands if c["type"] == "set_object"}
    fr4 = laminate.design.material_of(next(layer for layer in laminate.design.layers if layer.role == "rigid")).colour
    assert int(fr4[1:], 16) in colours
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    assert animation["options"]["play"] is True
    clips = {a["path"].rsplit("/", 1)[1]: a["clip"] for a in animation["animations"]}
    assert set(clips) == set(chain.link_names)
    for i, joint in enumerate(chain.joints):
        # the child's group turns in its parent's frame, to each limit and back
        track = next(t for t in clips[joint.child]["tracks"] if t["name"] == ".quaternion")
        values = np.array([k["value"] for k in track["keys"]])
        for limit in (joint.lower_rad, joint.upper_rad):
            q = np.zeros(chain.nq)
            q[i] = limit
            world = link_placements(chain, q)
            quat = _quaternion(world[joint.parent].rotation.T @ world[joint.child].rotation)
            nearest = min(np.linalg.norm(values - quat, axis=1).min(), np.linalg.norm(values + quat, axis=1).min())
            assert nearest < 1e-9, (joint.name, limit)
        # and moves only while its own joint sweeps: two keys a stretch at rest
        frames = [k["time"] for k in track["keys"]]
        assert len(frames) <= 2 * chain.nq + frames_per_sweep(chain) + 2


def test_the_nested_groups_put_every_link_where_forward_kinematics_does(built):
    """The groups' transforms composed from the root down (as three.js does) give each link's
    placement: at rest, and for any configuration the live viewer shows."""
    from kinematics.view.viewer import relative_placements, scene_paths

    _, chain, html = built
    transforms = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in _commands(html) if c["type"] == "set_transform"}
    paths = scene_paths(chain)
    rest = link_placements(chain, chain.neutral())
    for link, path in paths.items():
        parts = path.split("/")
        composed = np.eye(4)
        for depth in range(4, len(parts) + 1):  # below the root's own (centring) transform
            composed = composed @ transforms["/".join(parts[:depth])]
        assert np.allclose(composed, rest[link].homogeneous, atol=1e-12), link
    q = np.random.default_rng(4).uniform(chain.lower_rad, chain.upper_rad)
    world = link_placements(chain, q)
    relative = relative_placements(chain, world)
    for joint in chain.joints:
        assert np.allclose((world[joint.parent] * relative[joint.child]).homogeneous, world[joint.child].homogeneous, atol=1e-12)


def _chromium() -> str | None:
    for name in CHROMIUM_CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


def _screenshot(browser: str, page: Path, out: Path, profile: Path) -> Image.Image:
    subprocess.run(
        [
            browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            f"--user-data-dir={profile}", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
            f"--screenshot={out}", "--window-size=1000,750", "--virtual-time-budget=2000", page.as_uri(),
        ],
        check=True, timeout=120, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    return Image.open(out).convert("RGB")


def _laminate_pixels(image: Image.Image) -> int:
    """Pixels of the laminate's warm colours (FR4, TPU, pouches): meshcat's background is a
    blue gradient, so no background pixel is redder than it is blue."""
    rgb = np.asarray(image, dtype=int)
    return int(np.count_nonzero(rgb[..., 0] > rgb[..., 2] + 20))


def test_viewer_html_renders_the_laminate_in_chromium(built, tmp_path):
    browser = _chromium()
    if browser is None:
        pytest.fail("Chromium not found: install it with `apt-get install chromium`; the browser test never skips")
    _, _, html = built
    page = tmp_path / "viewer.html"
    page.write_text(html, encoding="utf-8")
    # the same page without the laminate (camera and scene settings kept): the background alone
    def keep(match: re.Match) -> str:
        kind = umsgpack.unpackb(base64.b64decode(match.group(1)))["type"]
        return "" if kind in ("set_object", "set_animation") else match.group(0)

    empty = tmp_path / "empty.html"
    empty.write_text(re.sub(r'^"([A-Za-z0-9+/=]+)",?\n', keep, html, flags=re.M), encoding="utf-8")
    shot = _screenshot(browser, page, tmp_path / "viewer.png", tmp_path / "profile")
    blank = _screenshot(browser, empty, tmp_path / "empty.png", tmp_path / "profile2")
    assert np.asarray(blank).std() > 1  # the viewer itself ran (gradient background drawn)
    assert _laminate_pixels(blank) == 0
    # ~1 % of the window at any pose of the sweep (0.5 % with the links edge-on); 0 without it
    assert _laminate_pixels(shot) > 0.002 * shot.width * shot.height, _laminate_pixels(shot)


# --- live viewer ------------------------------------------------------------------------------


def _listening(pids: set[int]) -> list[tuple[str, int]]:
    """(address, port) of every TCP socket in LISTEN state owned by ``pids`` (from /proc)."""
    inodes: dict[str, int] = {}
    for pid in pids:
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
                if target.startswith("socket:["):
                    inodes[target[8:-1]] = pid
        except OSError:
            continue
    found = []
    for table, width in (("/proc/net/tcp", 8), ("/proc/net/tcp6", 32)):
        with open(table) as f:
            next(f)
            for line in f:
                fields = line.split()
                local, state, inode = fields[1], fields[3], fields[9]
                if state != "0A" or inode not in inodes:  # 0A: LISTEN
                    continue
                address, port = local.split(":")
                host = ".".join(str(int(address[i : i + 2], 16)) for i in (6, 4, 2, 0)) if width == 8 else "ipv6:" + address
                found.append((host, int(port, 16)))
    return found


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except OSError:
                continue
            children.setdefault(ppid, []).append(int(entry))
    out, todo = {pid}, [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.add(child)
            todo.append(child)
    return out


def _start_view(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "laminate", "view", str(DESIGN), "--port", "0", *args],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )


def _stderr(proc: subprocess.Popen) -> str:
    """What the command wrote to its stderr (a PIPE), once it has ended."""
    return proc.stderr.read() if proc.stderr is not None else ""


def _wait_for_url(proc: subprocess.Popen) -> str:
    assert proc.stdout is not None  # PIPE
    line = proc.stdout.readline()
    match = re.match(r"viewer: (http://\S+)", line)
    assert match, f"no viewer URL printed: {line!r} {_stderr(proc) if proc.poll() is not None else ''}"
    return match.group(1)


def test_live_viewer_listens_on_loopback_only_and_stops_its_server():
    """The meshcat server of ``simulate --view``: a child process listening on 127.0.0.1 only."""
    from kinematics.view.viewer import LiveViewer

    laminate = build_laminate(load_design(DESIGN))
    with LiveViewer(laminate) as viewer:
        assert viewer.url.startswith("http://127.0.0.1:")
        tree = _descendants(viewer.server_pid)
        sockets = _listening(tree)
        assert len(sockets) >= 2, sockets  # ZeroMQ and the web server
        assert all(host == "127.0.0.1" for host, _ in sockets), sockets
        assert int(viewer.url.split(":")[2].split("/")[0]) in {port for _, port in sockets}
        with urllib.request.urlopen(viewer.url, timeout=10) as response:
            assert b"MeshCat" in response.read()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(os.path.exists(f"/proc/{pid}") for pid in tree):
        time.sleep(0.1)
    assert not [pid for pid in tree if os.path.exists(f"/proc/{pid}")]


def test_view_listens_on_loopback_only_and_stops_after_its_seconds():
    proc = _start_view("--seconds", "4")
    try:
        url = _wait_for_url(proc)
        assert url.startswith("http://127.0.0.1:")
        sockets = _listening({proc.pid})
        assert sockets == [("127.0.0.1", int(url.split(":")[2].strip("/")))], sockets
        with urllib.request.urlopen(url, timeout=10) as response:
            assert b"laminate studio" in response.read()
        with urllib.request.urlopen(url + "assets/meshcat.js", timeout=10) as response:
            assert b"MeshCat" in response.read()
        assert proc.wait(timeout=30) == 0, _stderr(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_view_stops_on_ctrl_c():
    proc = _start_view()
    try:
        _wait_for_url(proc)
        assert _listening({proc.pid})
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0, _stderr(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_view_of_a_missing_design_exits_2(tmp_path):
    from typer.testing import CliRunner

    from laminate.app.cli import app

    result = CliRunner().invoke(app, ["view", str(tmp_path / "nope.yaml"), "--seconds", "0"])
    assert result.exit_code == 2
    assert "file not found" in result.output
