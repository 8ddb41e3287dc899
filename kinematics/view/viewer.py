"""meshcat views of the laminate robot: a live viewer and a standalone HTML file.

Both draw the same scene (:func:`scene_commands`): every link's layer meshes
(:func:`kinematics.robot.meshes.link_meshes`, shared with the URDF step by the build) coloured by
material, each in its link's group. The groups nest along the tree (:func:`scene_paths`:
``/meshcat/laminate/base/link1/link2/...``, a link's pieces named ``@<piece>`` beside its child
links), each placed relative to its parent link, so a joint's motion is one key on one group
and everything beyond it follows.

- :func:`standalone_html` / :func:`write_viewer_html` (``OUT/viewer.html``): one file that needs no
  server. It embeds meshcat's own viewer script and the scene as msgpack commands, decoded in order
  on load, plus an animation that sweeps each joint in turn from 0 to its upper limit, down to its
  lower limit and back (looping). The commands are built as data (:mod:`kinematics.view.scene`),
  so writing the page does not import the meshcat package. Deterministic bytes: object ids are
  derived from scene paths, never random.
- :class:`LiveViewer` (``laminate view``): a meshcat server bound to **127.0.0.1 only**. meshcat's
  own ``ZMQWebSocketBridge`` binds its ZeroMQ socket to its ``host`` (127.0.0.1 by default) but
  calls tornado's ``listen(port)`` without an address, which binds the web server on every
  interface; :class:`_LoopbackBridge` passes ``address="127.0.0.1"`` to that ``listen``. The
  server runs as a child process (``python -m kinematics.view.viewer --serve``) that the viewer stops
  when it closes.
"""

from __future__ import annotations

import base64
import contextlib
import io
import math
import os
import signal
import subprocess
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import msgpack
import numpy as np
import pinocchio as pin
import umsgpack

from kinematics.robot.chain import Chain, build_chain
from kinematics.robot.kinematics import link_placements
from kinematics.robot.meshes import LinkMesh, link_meshes
from kinematics.view.scene import (
    Command,
    Lowered,
    set_animation,
    set_line,
    set_mesh,
    set_property,
    set_transform,
    viewer_script,
)
from laminate.design.provenance import stamp_line
from laminate.layout.layers.paths import Laminate

LOOPBACK = "127.0.0.1"
VIEWER_HTML = "viewer.html"
FPS = 30
# One joint's sweep, 0 -> upper -> lower -> 0, s: slow enough to follow by eye.
SWEEP_SECONDS = 3.0
# Cap on animation keys (links x frames) in the standalone file, so a long chain still gives a
# file a browser opens quickly (~100 bytes a key): long chains get shorter sweeps.
MAX_ANIMATION_KEYS = 60_000
# Fewest frames in one joint's sweep: enough for the motion to read as a sweep.
MIN_SWEEP_FRAMES = 12
# Camera: seen from the front left, above; at this many times the radius of the scene's bounding
# sphere (meshcat's camera has a 75 degree field of view: 1/sin(37.5 deg) = 1.64 just fits it).
CAMERA_DIRECTION = np.array([-0.35, -1.0, 1.1])
CAMERA_DISTANCE_RADII = 1.35
# Seconds to wait for the server process to print its addresses, and to exit when stopped.
SERVER_START_TIMEOUT_S = 20.0
SERVER_STOP_TIMEOUT_S = 5.0
# How often the server checks that the viewer that started it is still alive, ms.
ORPHAN_CHECK_MS = 1000

_ROOT = "/meshcat/laminate"
PIECE_MARK = "@"
"""A piece's name in its link's group starts with this, which no link name can (names start with a
letter): a link's pieces and its child links share the group without clashing."""


def scene_paths(chain: Chain) -> dict[str, str]:
    """Link name -> the path of its group, nested under its parent link's."""
    paths = {chain.link_names[0]: f"{_ROOT}/{chain.link_names[0]}"}
    for joint in chain.joints:  # depth first: a parent's path is made before its children's
        paths[joint.child] = f"{paths[joint.parent]}/{joint.child}"
    return paths


def relative_placements(chain: Chain, world: dict[str, pin.SE3]) -> dict[str, pin.SE3]:
    """Each link's placement in its parent link's frame (the base's in the world), from world ones."""
    out = {chain.link_names[0]: world[chain.link_names[0]]}
    for joint in chain.joints:
        out[joint.child] = world[joint.parent].actInv(world[joint.child])
    return out


def _colour(hex_colour: str) -> int:
    return int(hex_colour[1:], 16)


def _mesh_command(piece: LinkMesh, path: str) -> Command:
    extra: dict = {"flatShading": True}
    if piece.opacity < 1.0:
        extra["depthWrite"] = False  # translucent films must not hide what lies behind them
    return set_mesh(path, piece.mesh.vertices, piece.mesh.faces, _colour(piece.colour), piece.opacity, extra)


def sweep_at(chain: Chain, phase: float) -> np.ndarray:
    """The sweep's configuration at ``phase`` (rad): joint ``int(phase)`` is on its way
    0 -> upper -> lower -> 0 (a sine over the fraction of ``phase``), the others at 0.
    ``phase`` wraps around after the last joint."""
    q = np.zeros(chain.nq)
    index = math.floor(phase) % chain.nq
    w = math.sin(2.0 * math.pi * (phase - math.floor(phase)))
    joint = chain.joints[index]
    q[index] = w * joint.upper_rad if w >= 0 else -w * joint.lower_rad
    return q


def sweep_configurations(chain: Chain, frames_per_joint: int) -> np.ndarray:
    """Each joint in turn through :func:`sweep_at`, ``frames_per_joint`` frames each, ending flat:
    (n_joints * frames_per_joint + 1) x nq, rad."""
    frames = chain.nq * frames_per_joint
    qs = [sweep_at(chain, k / frames_per_joint) for k in range(frames)]
    return np.array(qs + [np.zeros(chain.nq)])


def frames_per_sweep(chain: Chain) -> int:
    """Frames in one joint's sweep: :data:`SWEEP_SECONDS` at :data:`FPS`, capped by the key budget;
    a multiple of 4, so the sweep lands exactly on both limits."""
    budget = MAX_ANIMATION_KEYS // max(1, chain.nq * len(chain.link_names))
    frames = max(MIN_SWEEP_FRAMES, min(round(SWEEP_SECONDS * FPS), budget))
    return int(4 * max(1, frames // 4))


def sweep_animation(chain: Chain, poses: np.ndarray) -> Command:
    """meshcat's animation command moving the link groups through ``poses`` (frames x links x 7,
    each link in its parent's frame, :func:`_link_poses`), one frame at :data:`FPS`, looping.

    A link's key is kept only where its pose changes on one side of it (linear interpolation
    between the kept keys gives the same motion): a group moves only while its own joint does.
    """
    paths = scene_paths(chain)
    clips = {}
    for k, link in enumerate(chain.link_names):
        keys = poses[:, k, :]
        moving = np.any(keys[1:] != keys[:-1], axis=1)
        keep = np.ones(len(keys), dtype=bool)
        keep[1:-1] = moving[:-1] | moving[1:]
        frames = np.flatnonzero(keep).tolist()
        kept = keys[keep]
        clips[paths[link]] = {"position": ("vector3", frames, kept[:, :3].tolist()),
                              "quaternion": ("quaternion", frames, kept[:, 3:].tolist())}
    return set_animation(clips, FPS, play=True, repetitions=math.inf)


BOUNDS_FRAMES = 200
"""About this many of the motion's frames are used to find the scene's bounding sphere."""


def _link_poses(chain: Chain, qs: np.ndarray, with_keys: bool) -> tuple[np.ndarray | None, np.ndarray]:
    """One forward-kinematics pass over the configurations ``qs``: every link's placement in its
    parent link's frame (the base's in the world) at each as (x, y, z, qx, qy, qz, qw) (m;
    three.js's quaternion order is x, y, z, w, as pin's coeffs), frames x links x 7 (None unless
    ``with_keys``), and the world 4 x 4 placements at every ``len(qs) // BOUNDS_FRAMES``-th frame,
    for the bounds. A link's frame is its joint's, so its relative placement is the joint's
    ``liMi``, which changes only with that joint's angle: other links keep the previous frame's
    numbers (a sweep moves one joint at a time)."""
    model = chain.model
    data = chain.scratch_data()
    ids = [chain.frame_id(name) for name in chain.link_names]
    index = {name: k for k, name in enumerate(chain.link_names)}
    joints = [(model.getJointId(j.name), index[j.child]) for j in chain.joints]  # in q order
    step = max(1, len(qs) // BOUNDS_FRAMES)
    keys = np.empty((len(qs), len(ids), 7)) if with_keys else None
    placements = []
    previous = None
    for f, q in enumerate(np.asarray(qs, dtype=float)):
        if keys is None and f % step:
            continue
        pin.framesForwardKinematics(model, data, q)
        if keys is not None:
            if previous is None:
                keys[f, 0] = pin.SE3ToXYZQUAT(data.oMf[ids[0]])
                changed: Iterable[int] = range(len(joints))
            else:
                keys[f] = keys[f - 1]
                changed = np.flatnonzero(q != previous).tolist()
            for j in changed:
                jid, k = joints[j]
                keys[f, k] = pin.SE3ToXYZQUAT(data.liMi[jid])
            previous = q
        if f % step == 0:
            placements.append(np.stack([data.oMf[i].homogeneous for i in ids]))
    return keys, np.stack(placements)


def _scene_bounds(chain: Chain, meshes: dict[str, tuple[LinkMesh, ...]], placements: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and radius (m) of a sphere holding every link at each of ``placements`` (frames x
    links x 4 x 4)."""
    corners = {}
    for link, pieces in meshes.items():
        lo = np.min([p.mesh.bounds[0] for p in pieces], axis=0)
        hi = np.max([p.mesh.bounds[1] for p in pieces], axis=0)
        corners[link] = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    box = np.stack([corners[link].T for link in chain.link_names])  # links x 4 x 8
    # one product per link
    points = np.concatenate([np.matmul(frame, box).transpose(0, 2, 1)[:, :, :3].reshape(-1, 3) for frame in placements])
    lo, hi = points.min(axis=0), points.max(axis=0)
    return (lo + hi) / 2.0, float(np.linalg.norm(hi - lo) / 2.0)


def scene_commands(laminate: Laminate, chain: Chain, animate: bool = True, motion: np.ndarray | None = None,
                   path_m: np.ndarray | None = None, meshes: dict[str, tuple[LinkMesh, ...]] | None = None) -> list:
    """The meshcat commands that draw ``laminate`` and, with ``animate``, loop an animation: the
    joint sweep, or ``motion`` (configurations one per frame at :data:`FPS`) when given.
    ``path_m`` (N x 3, m) is drawn as a line in the world, e.g. a desired tip path. ``meshes``:
    :func:`kinematics.robot.meshes.link_meshes` of the chain (made here when not given)."""
    meshes = meshes if meshes is not None else link_meshes(laminate, chain)
    qs = motion if motion is not None else sweep_configurations(chain, frames_per_sweep(chain))
    keys, placements = _link_poses(chain, qs, with_keys=animate)
    centre, radius = _scene_bounds(chain, meshes, placements)
    direction = CAMERA_DIRECTION / np.linalg.norm(CAMERA_DIRECTION)
    eye = direction * CAMERA_DISTANCE_RADII * max(radius, 1e-3)
    commands: list[Command] = [
        set_property("/Grid", "visible", False),
        set_property("/Axes", "visible", False),
        # The orbit controls always aim at the scene origin, so the laminate is moved to put the
        # middle of its motion there (the camera stays on the origin).
        set_transform(_ROOT, pin.SE3(np.eye(3), -centre).homogeneous),
        # meshcat's camera sits in a frame turned +90 deg about x (three.js is y-up): world
        # (x, y, z) is (x, -z, y) there, so a world offset (x, y, z) is written (x, z, -y).
        set_property("/Cameras/default/rotated/<object>", "position", [float(eye[0]), float(eye[2]), float(-eye[1])]),
    ]
    paths = scene_paths(chain)
    rest = relative_placements(chain, link_placements(chain, chain.neutral()))
    for link in chain.link_names:
        for piece in meshes[link]:
            commands.append(_mesh_command(piece, f"{paths[link]}/{PIECE_MARK}{piece.name}"))
        commands.append(set_transform(paths[link], rest[link].homogeneous))
    if path_m is not None:
        commands.append(_path_command(path_m))
    if keys is not None:
        commands.append(sweep_animation(chain, keys))
    return commands


PATH_NAME = "desired_path"
PATH_COLOUR = 0x1F77B4
PATH_WIDTH = 2  # an int, as meshcat writes it


def _path_command(path_m: np.ndarray) -> Command:
    points = np.asarray(path_m, dtype=np.float32)
    points = points[np.all(np.isfinite(points), axis=1)]
    return set_line(f"{_ROOT}/{PATH_NAME}", points, PATH_COLOUR, PATH_WIDTH, PATH_NAME)


def _ext(obj: object) -> msgpack.ExtType:
    # meshcat's typed arrays are umsgpack.Ext values (msgpack extension types)
    if isinstance(obj, umsgpack.Ext):
        return msgpack.ExtType(obj.type, obj.data)
    raise TypeError(f"cannot pack {type(obj).__name__}")


def _packed(command: Command) -> bytes:
    """The command as meshcat's own (umsgpack) bytes, packed by the C ``msgpack`` (~20x faster on
    a long chain's animation keys): str as str, bytes as bin, floats as doubles, dicts in order."""
    return msgpack.packb(command, default=_ext, use_bin_type=True)


def packed_commands(commands: list[Command]) -> list[bytes]:
    """Each command as the bytes meshcat's viewer decodes (``Viewer.handle_command_bytearray``)."""
    return [_packed(c) for c in commands]


def standalone_html(laminate: Laminate, chain: Chain | None = None, motion: np.ndarray | None = None,
                    path_m: np.ndarray | None = None, title: str | None = None,
                    meshes: dict[str, tuple[LinkMesh, ...]] | None = None) -> str:
    """A self-contained HTML page that shows the laminate and plays the joint sweep, or
    ``motion`` (configurations at :data:`FPS`) with ``path_m`` drawn, when given."""
    chain = chain or build_chain(laminate)
    commands = scene_commands(laminate, chain, motion=motion, path_m=path_m, meshes=meshes)
    blobs = ",\n".join(f'"{base64.b64encode(_packed(c)).decode("ascii")}"' for c in commands)
    title = title or f"{laminate.design.name} - laminate viewer"
    return f"""<!DOCTYPE html>
<!-- {stamp_line(laminate.design).replace("--", "- -")} -->
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{viewer_script()}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var commands = [
{blobs}
];
for (var i = 0; i < commands.length; i++) {{
  var text = atob(commands[i]);
  var bytes = new Uint8Array(text.length);
  for (var k = 0; k < text.length; k++) bytes[k] = text.charCodeAt(k);
  viewer.handle_command_bytearray(bytes);
}}
</script>
</body>
</html>
"""


def write_viewer_html(laminate: Laminate, folder: Path, chain: Chain | None = None,
                      meshes: dict[str, tuple[LinkMesh, ...]] | None = None) -> None:
    """Build step: ``OUT/viewer.html`` (of ``chain`` and ``meshes`` when given)."""
    (Path(folder) / VIEWER_HTML).write_text(standalone_html(laminate, chain, meshes=meshes), encoding="utf-8")


# --- live viewer ------------------------------------------------------------------------------


def _serve() -> None:
    """Run a meshcat server on 127.0.0.1 until SIGTERM or SIGINT (the child process's body)."""
    from meshcat.servers.zmqserver import ZMQWebSocketBridge
    from tornado.ioloop import PeriodicCallback

    class _LoopbackBridge(ZMQWebSocketBridge):
        def make_app(self) -> Any:  # a tornado Application (meshcat's base class is untyped)
            app = super().make_app()
            listen = app.listen
            # meshcat calls app.listen(port) with no address, i.e. every interface
            app.listen = lambda port, **kwargs: listen(port, address=LOOPBACK, **kwargs)
            return app

    bridge = _LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    for sig in (signal.SIGTERM, signal.SIGINT):
        bridge.ioloop.asyncio_loop.add_signal_handler(sig, bridge.ioloop.stop)
    parent = os.getppid()

    def stop_if_orphaned() -> None:  # the viewer died without stopping us (e.g. SIGKILL)
        if os.getppid() != parent:
            bridge.ioloop.stop()

    PeriodicCallback(stop_if_orphaned, ORPHAN_CHECK_MS).start()
    bridge.run()


class LiveViewer:
    """A meshcat viewer of ``laminate`` served on 127.0.0.1; use as a context manager."""

    def __init__(self, laminate: Laminate, chain: Chain | None = None):
        import meshcat

        self.chain = chain or build_chain(laminate)
        self.server = self._start_server()
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its own banner
                self.vis = meshcat.Visualizer(zmq_url=self.zmq_url)
            for command in scene_commands(laminate, self.chain, animate=False):
                self.vis.window.send(Lowered(command))
        except BaseException:
            self.close()
            raise

    def _start_server(self) -> subprocess.Popen:
        root = str(Path(__file__).resolve().parents[2])
        env = dict(os.environ)
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        proc = subprocess.Popen(
            [sys.executable, "-u", "-m", "kinematics.view.viewer", "--serve"],
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, env=env,
            start_new_session=True,  # Ctrl-C goes to us; we stop the server ourselves
        )
        urls: dict[str, str] = {}
        assert proc.stdout is not None  # stdout=PIPE
        while len(urls) < 2:
            line = proc.stdout.readline().decode("utf-8").strip()
            if not line:
                proc.kill()
                proc.wait()
                raise RuntimeError("the meshcat server exited before printing its addresses")
            key, _, value = line.partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
        self.zmq_url, self.url = urls["zmq_url"], urls["web_url"]
        return proc

    @property
    def server_pid(self) -> int:
        return self.server.pid

    def draw_path(self, path_m: np.ndarray) -> None:
        """Draw a line through ``path_m`` (N x 3, m), e.g. a desired tip path."""
        self.vis.window.send(Lowered(_path_command(path_m)))

    def show(self, q: np.ndarray) -> None:
        """Place every link at configuration ``q`` (rad)."""
        paths = scene_paths(self.chain)
        for link, pose in relative_placements(self.chain, link_placements(self.chain, q)).items():
            self.vis.window.send(Lowered(set_transform(paths[link], pose.homogeneous)))

    def close(self) -> None:
        """Stop the server process (SIGTERM, then SIGKILL if it lingers)."""
        proc = getattr(self, "server", None)
        if proc is None or proc.poll() is not None:
            return
        proc.terminate()
        try:
            proc.wait(timeout=SERVER_STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


if __name__ == "__main__" and sys.argv[1:] == ["--serve"]:
    _serve()
