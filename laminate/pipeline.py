"""What ``laminate build`` writes, as an ordered list of named steps.

Each step is a function ``(laminate, folder) -> None`` that writes its files into ``folder``
(a temporary folder the command line moves into place when every step has succeeded). The
manifest is written last, by the command line, over everything the steps wrote.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from laminate.geometry import Laminate

Step = Callable[[Laminate, Path], None]


def build_steps() -> list[tuple[str, Step]]:
    """The build's steps in order. Imported lazily so ``laminate check`` stays light."""
    from export.dxf import write_cut_files
    from export.fabrication import write_fabrication_sheet
    from export.preview import write_previews
    from export.settings import write_settings

    return [
        ("cut files", write_cut_files),
        ("laser settings", write_settings),
        ("previews", write_previews),
        ("fabrication sheet", write_fabrication_sheet),
    ]
