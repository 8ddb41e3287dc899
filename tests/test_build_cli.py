"""``laminate build`` and ``laminate check`` end to end: outputs, manifest, determinism, atomicity."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from conftest import DESIGNS, REPO, SHIPPED
from export.preview import layer_colours
from laminate import __version__
from laminate.app.cli import app
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate
from laminate.layout.layers.registration import FIXTURE_LAYER

runner = CliRunner()

# A design that validates and lays out, but whose pouch material has no 'bond' laser setting:
# the build fails in the settings step, after the cut files are already written.
NO_BOND_SETTING = """\
name: no_bond
materials:
  tpu_no_bond:
    density_kg_m3: 1150
    laser:
      cut_bond: {power_pct: 80, speed_pct: 100, ppi: 500}
stack:
  layers:
    - {name: pouch_top, role: pouch, material: tpu_no_bond, thickness_mm: 0.045, plies: 2}
    - {name: adhesive_top, role: adhesive, material: silicone_adhesive, thickness_mm: 0.05}
    - {name: fr4, role: rigid, material: fr4, thickness_mm: 0.254}
    - {name: adhesive_bottom, role: adhesive, material: silicone_adhesive, thickness_mm: 0.05}
    - {name: pouch_bottom, role: pouch, material: tpu_no_bond, thickness_mm: 0.045, plies: 2}
linkage:
  chain:
    base: {name: base, length_mm: 40, width_mm: 32}
    links:
      - name: arm
        length_mm: 40
        joint: {name: joint, gap_mm: 1.5, pouch: {length_mm: 12, width_mm: 12}}
"""


def tree_bytes(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def cli_command() -> list[str]:
    """The command line as a separate process: ``python -m laminate``."""
    return [sys.executable, "-m", "laminate"]


# --- outputs and manifest --------------------------------------------------------------------


@pytest.mark.parametrize("name", SHIPPED)
def test_build_writes_the_cut_files_of_every_layer(name, shipped_builds):
    out = shipped_builds[name]
    design = load_design(DESIGNS / f"{name}.yaml")
    names = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    expected = {f"cut/{i:02d}_{layer.name}.dxf" for i, layer in enumerate(design.layers, start=1)}
    expected |= {"cut/release.dxf", "cut/laminate.dxf", "cut/cut_settings.csv", "cut/cut_settings.json"}
    expected |= {"manifest.json", "fabrication.md", "preview.png", "preview.svg"}
    assert expected <= names
    assert not [n for n in names if Path(n).name.startswith(".")], "no temporary files left behind"


@pytest.mark.parametrize("name", SHIPPED)
def test_manifest_lists_every_file_with_its_sha256(name, shipped_builds):
    out = shipped_builds[name]
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    files = {k: v for k, v in tree_bytes(out).items() if k != "manifest.json"}
    assert manifest["files"] == {k: sha256(v) for k, v in files.items()}
    assert manifest["design"] == name
    assert manifest["design_sha256"] == load_design(DESIGNS / f"{name}.yaml").content_hash
    assert __version__ in manifest["generator"]


@pytest.mark.parametrize("name", SHIPPED)
def test_previews_and_fabrication_sheet_read_back(name, shipped_builds):
    out = shipped_builds[name]
    design = load_design(DESIGNS / f"{name}.yaml")
    with Image.open(out / "preview.png") as image:
        image.verify()
    root = ET.parse(out / "preview.svg").getroot()
    assert root.tag.endswith("svg")
    # one group per layer and process the laminate cuts, each in its layer's colour (the release in
    # its own), and every group's colour is in the PNG: the legend and the paths drawn in it
    laminate = build_laminate(design)
    expected = {f"{p.layer}_{p.process}" for p in laminate.paths if p.layer != FIXTURE_LAYER}
    groups = {g.get("id"): g for g in root.iter("{http://www.w3.org/2000/svg}g") if g.get("id")}
    assert set(groups) == expected
    with Image.open(out / "preview.png") as image:
        pixels = {tuple(c) for c in np.asarray(image.convert("RGB")).reshape(-1, 3).tolist()}
    colours = layer_colours(laminate)
    for layer in design.layers:
        stroke = colours[layer.name]
        assert any(g[0].get("stroke") == stroke
                   for name, g in groups.items() if name is not None and name.startswith(layer.name + "_"))
        assert tuple(int(stroke[i : i + 2], 16) for i in (1, 3, 5)) in pixels, layer.name
    sheet = (out / "fabrication.md").read_text(encoding="utf-8")
    for index, layer in enumerate(design.layers, start=1):
        assert f"cut/{index:02d}_{layer.name}.dxf" in sheet
    assert design.content_hash[:16] in sheet


def _rgb(colour: str) -> tuple[int, ...]:
    return tuple(int(colour[i : i + 2], 16) for i in (1, 3, 5))


@pytest.mark.parametrize("name", SHIPPED)
def test_the_two_pouch_layers_have_their_own_colours_in_the_preview(name, shipped_builds):
    """Top and bottom pouch films are one material: the preview tells their welds apart, the top
    in the material's colour, the bottom in a darker shade of it, in the SVG and in the PNG."""
    out = shipped_builds[name]
    design = load_design(DESIGNS / f"{name}.yaml")
    top, bottom = (layer.name for layer in design.layers if layer.role == "pouch")
    root = ET.parse(out / "preview.svg").getroot()
    strokes = {str(g.get("id")): str(g[0].get("stroke")) for g in root.iter("{http://www.w3.org/2000/svg}g") if g.get("id")}
    top_colours = {c for group, c in strokes.items() if group.startswith(f"{top}_")}
    bottom_colours = {c for group, c in strokes.items() if group.startswith(f"{bottom}_")}
    assert top_colours == {design.material_of(design.layers[0]).colour.lower()}
    assert len(bottom_colours) == 1 and not top_colours & bottom_colours
    (top_rgb,), (bottom_rgb,) = ({_rgb(c) for c in top_colours}, {_rgb(c) for c in bottom_colours})
    assert sum(bottom_rgb) < sum(top_rgb), "the lower face is the darker"
    frame = next(r for r in root.iter("{http://www.w3.org/2000/svg}rect") if r.get("stroke") == "#000000")
    x, y, w, h = (round(float(frame.get(k, ""))) for k in ("x", "y", "width", "height"))
    with Image.open(out / "preview.png") as image:
        plot = np.asarray(image.convert("RGB"))[y : y + h, x : x + w]  # the drawing, not its legend
    for colour in (top_rgb, bottom_rgb):
        assert int((plot == colour).all(axis=2).sum()) > 50, colour


def test_batch_commands_switch_the_cycle_collector_off_and_back_on():
    import gc

    from laminate.app.cli.common import without_cycle_collection

    assert gc.isenabled()
    with without_cycle_collection():
        assert not gc.isenabled()
    assert gc.isenabled()
    with pytest.raises(ValueError), without_cycle_collection():
        raise ValueError("a failed build")
    assert gc.isenabled()
    gc.disable()  # a caller that had it off keeps it off
    try:
        with without_cycle_collection():
            pass
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_default_output_folder_is_out_slash_design_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["build", str(DESIGNS / "single_joint.yaml")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "out" / "single_joint" / "manifest.json").is_file()
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["single_joint"]


def test_check_reports_the_linkage_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = DESIGNS / "manipulator_3dof.yaml"
    result = runner.invoke(app, ["check", str(path), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    design = load_design(path)
    assert report["ok"] is True
    assert report["content_sha256"] == design.content_hash
    assert report["links"] == design.link_names
    assert [(t["joint"], t["parent"], t["child"]) for t in report["topology"]] == [
        ("j1", "base", "link1"), ("j2", "link1", "link2"), ("j3", "link2", "link3")
    ]
    assert report["layers"] == [layer.name for layer in design.layers]
    assert list(tmp_path.iterdir()) == []


# --- determinism -----------------------------------------------------------------------------


def test_module_entry_point_runs_the_cli():
    result = subprocess.run([*cli_command(), "--help"], capture_output=True, text=True, cwd=REPO, timeout=60, check=False)
    assert result.returncode == 0, result.stderr
    assert "build" in result.stdout and "check" in result.stdout


# The entity types of the cut files (ezdxf once wrote its CLASSES section in their set order),
# and a larger set of strings.
PROBE_SETS = "print(list({'CIRCLE', 'LWPOLYLINE'}))\nprint(list({'CIRCLE', 'LWPOLYLINE', 'LAYER', 'LTYPE', 'STYLE'}))"


def set_orders(seed: str) -> list[str]:
    env = {**os.environ, "PYTHONHASHSEED": seed}
    return subprocess.run([sys.executable, "-c", PROBE_SETS], capture_output=True, text=True, env=env,
                          check=True).stdout.splitlines()


def two_reordering_seeds() -> tuple[str, str]:
    """Two hash seeds under which this interpreter iterates every probe set in a different
    order, so output that depends on set order differs between the two builds."""
    first = set_orders("1")
    for seed in range(2, 50):
        if all(a != b for a, b in zip(first, set_orders(str(seed)), strict=True)):
            return "1", str(seed)
    raise AssertionError("no hash seed reorders the probe sets")


def test_builds_are_byte_identical_across_processes_and_hash_seeds(tmp_path):
    jobs = []
    seeds = two_reordering_seeds()
    for name in SHIPPED:
        for seed in seeds:
            out = tmp_path / seed / name
            env = {**os.environ, "PYTHONHASHSEED": seed}
            process = subprocess.Popen(
                [*cli_command(), "build", str(DESIGNS / f"{name}.yaml"), "-o", str(out)],
                cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            )
            jobs.append((name, seed, out, process))
    trees: dict[str, list[dict[str, bytes]]] = {}
    for name, seed, out, process in jobs:
        _stdout, stderr = process.communicate(timeout=120)
        assert process.returncode == 0, (name, seed, stderr)
        trees.setdefault(name, []).append(tree_bytes(out))
    for name, (first, second) in trees.items():
        assert sorted(first) == sorted(second), name
        differing = sorted(k for k in first if first[k] != second[k])
        assert not differing, f"{name}: files differ between builds: {differing}"


# --- atomic output ---------------------------------------------------------------------------


def test_failed_build_leaves_no_target_folder(tmp_path):
    design = tmp_path / "no_bond.yaml"
    design.write_text(NO_BOND_SETTING)
    target = tmp_path / "out" / "no_bond"
    result = runner.invoke(app, ["build", str(design), "-o", str(target)])
    assert result.exit_code == 2, result.output
    assert "materials.tpu_no_bond.laser" in result.output and "'bond'" in result.output
    assert "Traceback" not in result.output
    assert not target.exists()
    leftovers = list(target.parent.iterdir()) if target.parent.exists() else []
    assert leftovers == [], "the temporary folder must be removed"


@pytest.mark.parametrize("failure", ["bad design", "failing step"])
def test_failed_build_leaves_an_existing_output_untouched(tmp_path, failure, shipped_builds):
    good = tmp_path / "single_joint.yaml"
    good.write_text((DESIGNS / "single_joint.yaml").read_text())
    target = tmp_path / "out"
    shutil.copytree(shipped_builds["single_joint"], target)
    before = tree_bytes(target)

    bad = tmp_path / "bad.yaml"
    if failure == "bad design":
        bad.write_text(good.read_text().replace("gap_mm: 1.5", "gap_mm: -1.5"))
    else:
        bad.write_text(NO_BOND_SETTING)
    result = runner.invoke(app, ["build", str(bad), "-o", str(target)])
    assert result.exit_code == 2, result.output
    assert tree_bytes(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml", "out", "single_joint.yaml"]


@pytest.mark.parametrize("error", [RuntimeError, "design"])
def test_a_step_failing_after_others_wrote_files_leaves_the_old_output(tmp_path, monkeypatch, error, shipped_builds):
    """Fault injection: after the cut files are written, a step writes a file and then fails."""
    import laminate.app.pipeline as pipeline
    from laminate.design.errors import DesignError, Problem

    target = tmp_path / "out"
    source = DESIGNS / "single_joint.yaml"
    shutil.copytree(shipped_builds["single_joint"], target)
    before = tree_bytes(target)
    real_steps = pipeline.build_steps

    def failing(context, folder):
        (folder / "half_written.txt").write_text("partial")
        if error == "design":
            raise DesignError(Problem("injected failure", field="linkage"), str(source))
        raise error("injected failure")

    monkeypatch.setattr(pipeline, "build_steps", lambda: [real_steps()[0], ("failing", failing)])
    result = runner.invoke(app, ["build", str(source), "-o", str(target)])
    assert result.exit_code == (2 if error == "design" else 1), result.output
    assert tree_bytes(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"], "the temporary folder is removed"


def test_successful_rebuild_replaces_the_old_folder(tmp_path):
    """A previous build is replaced, the files only it had (the 3-DOF arm's link meshes) removed;
    tests/test_output_folders.py has what is refused instead."""
    target = tmp_path / "out"
    target.mkdir()
    assert runner.invoke(app, ["build", str(DESIGNS / "manipulator_3dof.yaml"), "-o", str(target)]).exit_code == 0
    assert any("link3" in name for name in tree_bytes(target))
    first = DESIGNS / "single_joint.yaml"
    assert runner.invoke(app, ["build", str(first), "-o", str(target)]).exit_code == 0
    assert not any("link3" in name for name in tree_bytes(target))
    manifest = json.loads((target / "manifest.json").read_text())
    assert manifest["design"] == "single_joint"
    result = runner.invoke(app, ["build", str(DESIGNS / "manipulator_3dof.yaml"), "-o", str(target)])
    assert result.exit_code == 0, result.output
    manifest = json.loads((target / "manifest.json").read_text())
    assert manifest["design"] == "manipulator_3dof"
    assert set(manifest["files"]) | {"manifest.json"} == set(tree_bytes(target))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"], "no old or temporary folder left"


def test_the_build_context_makes_each_shared_piece_once_and_steps_write_the_same_bytes_in_any_order(tmp_path):
    """Each step reads the context and writes only its own files: run in reverse order, on a fresh
    context, they give the same bytes; the chain, meshes and rule results are made once."""
    from export.manifest import write_manifest
    from laminate.app.pipeline import BuildContext, build_steps, write_outputs
    from laminate.design.spec import load_design
    from laminate.layout.build import build_laminate

    laminate = build_laminate(load_design(DESIGNS / "manipulator_3dof.yaml"))
    (tmp_path / "forward").mkdir()
    (tmp_path / "reverse").mkdir()
    labels: list[str] = []
    context = BuildContext(laminate)
    write_outputs(context, tmp_path / "forward", labels.append)
    assert labels == [label for label, _ in build_steps()] + ["manifest"]
    assert context.chain is context.chain and context.meshes is context.meshes
    assert context.rule_results is context.rule_results
    reverse = BuildContext(laminate)
    for _, step in reversed(build_steps()):
        step(reverse, tmp_path / "reverse")
    write_manifest(laminate, tmp_path / "reverse")
    assert tree_bytes(tmp_path / "forward") == tree_bytes(tmp_path / "reverse")
