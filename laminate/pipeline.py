"""What ``laminate build`` writes, as an ordered list of named steps.

Each step is a function ``(laminate, folder) -> None`` that writes its files into ``folder``
(a temporary folder the command line moves into place when every step has succeeded). The
manifest is written last, by the command line, over everything the steps wrote.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional

from laminate.geometry import Laminate

Step = Callable[[Laminate, Path], None]


def build_steps() -> list[tuple[str, Step]]:
    """The build's steps in order. Imported lazily so ``laminate check`` stays light."""
    from export.dxf import write_cut_files
    from export.fabrication import write_fabrication_sheet
    from export.joints_plot import write_joints_plot
    from export.preview import write_previews
    from export.settings import write_settings
    from export.workspace_plot import write_workspace_png
    from kinematics.urdf import write_robot
    from kinematics.viewer import write_viewer_html

    return [
        ("cut files", write_cut_files),
        ("laser settings", write_settings),
        ("previews", write_previews),
        ("fabrication sheet", write_fabrication_sheet),
        ("robot model", write_robot),
        ("viewer", write_viewer_html),
        ("workspace", write_workspace_png),
        ("joint torques", write_joints_plot),
    ]


def write_outputs(laminate: Laminate, folder: Path, on_step: Optional[Callable[[str], None]] = None) -> None:
    """Run every build step into ``folder``, then write the manifest over what they wrote."""
    from export.manifest import write_manifest

    for label, step in build_steps():
        if on_step is not None:
            on_step(label)
        step(laminate, folder)
    if on_step is not None:
        on_step("manifest")
    write_manifest(laminate, folder)
