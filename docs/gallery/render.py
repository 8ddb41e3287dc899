"""The README's gallery pictures: each gallery design's build preview (``preview.png``, scaled
down) and a 3-D view of it posed, every joint at 55 % of its upper limit (folded toward the top
face), as the build's meshcat viewer draws it, captured with headless Chromium (SwiftShader WebGL).

    .venv/bin/python docs/gallery/render.py      # writes docs/gallery/<design>_{preview,3d}.png
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from kinematics.robot.chain import build_chain
from kinematics.view.viewer import standalone_html
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate

REPO = Path(__file__).resolve().parents[2]
OUT = REPO / "docs" / "gallery"
GALLERY = ("gripper_2finger", "arm_4dof_oblique", "tree_3arms", "paddle_2dof_dxf")
POSE_SHARE = 0.55  # of each joint's upper limit
WIDTH_PX = 520  # pictures are scaled to this width and to a 64-colour palette: small PNGs
CHROMIUM = ("chromium", "chromium-browser", "google-chrome")


def _small(source: Path, target: Path) -> None:
    image = Image.open(source).convert("RGB")
    image = image.resize((WIDTH_PX, round(image.height * WIDTH_PX / image.width)), Image.Resampling.LANCZOS)
    image.quantize(colors=64).save(target, optimize=True)


def _screenshot(browser: str, html: Path, png: Path) -> None:
    subprocess.run([browser, "--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                    "--window-size=900,640", "--virtual-time-budget=4000", f"--screenshot={png}", html.as_uri()],
                   check=True, capture_output=True, timeout=120)


def main() -> None:
    browser = next((b for b in CHROMIUM if shutil.which(b)), None)
    if browser is None:
        sys.exit("no Chromium found (the 3-D views are screenshots of the viewer page)")
    with tempfile.TemporaryDirectory() as tmp:
        for name in GALLERY:
            folder = Path(tmp) / name
            subprocess.run([sys.executable, "-m", "laminate", "build", str(REPO / "designs" / f"{name}.yaml"), "-o", str(folder)],
                           check=True, capture_output=True)
            _small(folder / "preview.png", OUT / f"{name}_preview.png")
            laminate = build_laminate(load_design(REPO / "designs" / f"{name}.yaml"))
            chain = build_chain(laminate)
            pose = POSE_SHARE * chain.upper_rad
            html = Path(tmp) / f"{name}.html"
            html.write_text(standalone_html(laminate, chain, motion=np.repeat(pose[None, :], 2, axis=0)), encoding="utf-8")
            _screenshot(browser, html, Path(tmp) / f"{name}.png")
            _small(Path(tmp) / f"{name}.png", OUT / f"{name}_3d.png")
            print(f"{name}: {OUT / f'{name}_preview.png'}, {OUT / f'{name}_3d.png'}")


if __name__ == "__main__":
    main()
