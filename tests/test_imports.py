"""What the everyday commands leave unloaded. ``laminate build`` draws its pictures, meshes and
viewer without matplotlib, scipy, trimesh, meshcat (its server stack: tornado, pyzmq, IPython)
or numba, and ``laminate check`` also without ezdxf, pinocchio or Pillow: each of those costs
0.05-0.45 s to import (``bench/build.py`` and ``bench/cli.py`` time the commands). Whole
processes, as a user runs them."""

from __future__ import annotations

import subprocess
import sys

import pytest

from conftest import DESIGNS

# Runs the command line with the arguments after the output file's path, and writes the names
# of the modules loaded by the time it exits into that file.
PROBE = (
    "import atexit, sys\n"
    "out = sys.argv.pop(1)\n"
    "atexit.register(lambda: open(out, 'w').write('\\n'.join(sorted(sys.modules))))\n"
    "from laminate.app.cli import main\n"
    "sys.argv[0] = 'laminate'\n"
    "main()\n"
)
NEVER_IN_A_BUILD = {"matplotlib", "scipy", "trimesh", "meshcat", "tornado", "zmq", "IPython", "numba"}
NEVER_IN_A_CHECK = NEVER_IN_A_BUILD | {"ezdxf", "pinocchio", "PIL"}


def _modules(tmp_path, *args: str) -> set[str]:
    out = tmp_path / "modules.txt"
    result = subprocess.run([sys.executable, "-c", PROBE, str(out), *args], capture_output=True, text=True, cwd=tmp_path,
                            check=False)
    assert result.returncode == 0, result.stderr
    return set(out.read_text().split())


def _loaded(tmp_path, *args: str) -> set[str]:
    """The top-level packages loaded."""
    return {m.split(".")[0] for m in _modules(tmp_path, *args)}


@pytest.mark.parametrize("design", ["single_joint", "manipulator_3dof"])
def test_a_build_loads_no_plotting_mesh_or_server_library(design, tmp_path):
    loaded = _loaded(tmp_path, "build", str(DESIGNS / f"{design}.yaml"), "-o", str(tmp_path / "out"))
    assert (tmp_path / "out" / "viewer.html").is_file() and (tmp_path / "out" / "workspace.png").is_file()
    assert {"ezdxf", "pinocchio", "PIL", "manifold3d"} <= loaded  # it did the work
    assert not loaded & NEVER_IN_A_BUILD


def test_check_loads_neither_the_dxf_writer_nor_the_robot(tmp_path):
    loaded = _loaded(tmp_path, "check", str(DESIGNS / "manipulator_3dof.yaml"))
    assert {"shapely", "pydantic"} <= loaded
    assert not loaded & NEVER_IN_A_CHECK


# What a simulation has no use for unless it asks: plots are drawn directly (drawing.panels), the
# preview controller's filter (scipy.signal) and the tip task's placement (scipy.optimize) load
# with them. Together they were 3 s of a 5 s single-joint simulation.
NEVER_IN_A_JOINT_SIMULATION = {"matplotlib", "scipy.signal", "scipy.optimize", "scipy.stats"}


@pytest.mark.parametrize("design, task, plots", [
    ("single_joint", "sine", {"tracking.png", "estimate.png", "pump.png"}),
    ("manipulator_3dof", "step", {"joints.png", "pressures.png", "tip.png"}),
])
def test_a_simulation_draws_its_plots_without_a_plotting_library(design, task, plots, tmp_path):
    out = tmp_path / "out"
    loaded = _modules(tmp_path, "simulate", str(DESIGNS / f"{design}.yaml"), "--task", task, "--duration", "1", "-o", str(out))
    assert plots <= {p.name for p in out.iterdir()}
    assert not loaded & NEVER_IN_A_JOINT_SIMULATION, loaded & NEVER_IN_A_JOINT_SIMULATION
