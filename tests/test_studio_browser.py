"""The studio page in real Chromium (the system's, driven by playwright): it loads, a layer
toggles, an edit that breaks a design rule shows its markers and the fix removes them, a design
that fails to lay out keeps the last good view under a banner, a slider poses the model where
Pinocchio puts it, a simulation runs and plays, and ``laminate view`` serves the 3-D panel with
sliders. Screenshots are kept in ``test-artifacts/studio/`` (git-ignored)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from playwright.sync_api import sync_playwright

from kinematics.robot.chain import build_chain
from kinematics.robot.kinematics import link_placements
from kinematics.view.viewer import relative_placements
from laminate.design.spec import load_design
from laminate.layout.build import build_laminate
from laminate.rules import RULES
from studio_support import REPO, artifact, chromium_path, served

DESIGN = REPO / "designs" / "manipulator_3dof.yaml"
UPDATE_TIMEOUT_MS = 60_000
SIMULATION_TIMEOUT_MS = 300_000
BROWSER_ARGS = ["--no-sandbox", "--disable-gpu-sandbox", "--no-first-run", "--disable-background-networking"]


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    path = chromium_path()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=path, args=BROWSER_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def design(tmp_path) -> Path:
    path = tmp_path / "arm" / "arm.yaml"
    path.parent.mkdir()
    path.write_text(DESIGN.read_text(), encoding="utf-8")
    return path


@pytest.fixture
def opened(browser) -> Iterator[Any]:
    """Open a URL in a new page: (the page, the script errors it raises); closed after the test."""
    pages = []

    def open_page(url: str):
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        pages.append(page)
        errors: list[str] = []
        page.on("pageerror", lambda err: errors.append(str(err)))
        page.goto(url, wait_until="domcontentloaded", timeout=UPDATE_TIMEOUT_MS)
        page.wait_for_function("window.studio && window.studio.version >= 1", timeout=UPDATE_TIMEOUT_MS)
        return page, errors

    yield open_page
    for page in pages:
        page.close()


def _wait(page, condition: str) -> None:
    """Until ``condition`` (JavaScript) holds on the page, after the update it is waiting for is
    fully shown. A save can reach the server in two events (the file emptied, then written): the
    page may show the half-written file's error first, then the file."""
    page.wait_for_function(f"window.studio.version === window.studio.state.version && ({condition})",
                           timeout=UPDATE_TIMEOUT_MS)


def test_the_page_loads_and_a_layer_toggles(opened, design):
    with served("serve", design) as (url, _):
        page, errors = opened(url)
        assert page.locator("#rules tbody tr").count() == len(RULES)
        assert page.locator("#joints tbody tr").count() == 3
        assert "pumps' sustained pressure" in page.locator("#joints thead").inner_text()
        assert "rated pressure" in page.locator("#joints thead").inner_text()
        assert page.locator("#sliders input[type=range]").count() == 3
        group = page.locator("#preview svg > g#pouch_bottom_bond")
        assert group.is_visible()
        page.screenshot(path=artifact("loaded.png"), full_page=True)
        page.locator("#layers input[data-group=pouch_bottom_bond]").uncheck()
        assert not group.is_visible()
        assert page.locator("#preview svg > g#pouch_top_bond").is_visible()
        page.locator("#layers input[data-group=pouch_bottom_bond]").check()
        assert group.is_visible()
        for name in ("torques", "workspace"):
            page.wait_for_function(f"document.getElementById('{name}').naturalWidth > 0", timeout=UPDATE_TIMEOUT_MS)
        assert errors == []


def test_an_edit_that_breaks_a_rule_shows_its_markers_and_the_fix_removes_them(opened, design):
    text = design.read_text()
    with served("serve", design) as (url, _):
        page, errors = opened(url)
        assert page.locator("#preview g#DRC polygon").count() == 0
        design.write_text(text.replace("gap_mm: 1.0", "gap_mm: 0.2", 1), encoding="utf-8")
        _wait(page, "document.querySelectorAll('#preview g#DRC polygon').length > 0")
        markers = page.locator("#preview g#DRC polygon")
        assert markers.count() == 3
        assert page.locator("#rules tr[data-rule=min_cut_feature] td").nth(1).inner_text() == "fail"
        view_box = page.locator("#preview svg").get_attribute("viewBox")
        markers.first.hover()
        assert "min_cut_feature" in page.locator("#marker-info").inner_text()
        assert "0.3 mm" in markers.first.locator("title").text_content()
        markers.first.click()
        assert page.locator("#preview svg").get_attribute("viewBox") != view_box  # zoomed to the marker
        page.screenshot(path=artifact("rule_broken.png"), full_page=True)
        design.write_text(text, encoding="utf-8")
        _wait(page, "!studio.state.failure && document.querySelectorAll('#preview g#DRC polygon').length === 0")
        assert page.locator("#rules tr.fail").count() == 0
        assert errors == []


def test_a_layout_failure_keeps_the_last_view_under_a_banner(opened, design):
    text = design.read_text()
    with served("serve", design) as (url, _):
        page, errors = opened(url)
        preview = page.locator("#preview").inner_html()
        design.write_text(text.replace("width_mm: 34}", "width_mm: 12}"), encoding="utf-8")
        _wait(page, "studio.state.failure && studio.state.failure.stage === 'layout'")
        banner = page.locator("#banner")
        assert banner.is_visible()
        assert f"{design}:9: linkage:" in banner.inner_text() and "widen the link" in banner.inner_text()
        assert page.locator("#failing svg g#failing polygon").count() >= 1
        assert page.locator("#preview").inner_html() == preview  # the last good view is kept
        page.screenshot(path=artifact("layout_failure.png"), full_page=True)
        design.write_text(text, encoding="utf-8")
        _wait(page, "!studio.state.failure")
        assert not banner.is_visible()
        assert errors == []


def _link_matrix(page, k: int) -> np.ndarray:
    """The three.js matrix (4 x 4) of joint ``k``'s child link group."""
    values = page.evaluate("""(k) => { const parts = studio.joints[k].path.split('/').filter((x) => x);
        const node = studio.viewer.scene_tree.find(parts); node.object.updateMatrix();
        return Array.from(node.object.matrix.elements); }""", k)
    return np.array(values).reshape(4, 4).T


def test_a_slider_poses_the_model_where_pinocchio_puts_it(opened, design):
    chain = build_chain(build_laminate(load_design(design)))
    with served("serve", design) as (url, _):
        page, errors = opened(url)
        rest = _link_matrix(page, 1)
        page.locator("#slider-1").fill("30")
        q = np.array(page.evaluate("studio.q"))
        assert q[1] == pytest.approx(np.radians(30), abs=np.radians(0.1)) and q[0] == q[2] == 0
        moved = _link_matrix(page, 1)
        assert not np.allclose(moved, rest, atol=1e-3)
        expected = relative_placements(chain, link_placements(chain, q))
        for k, joint in enumerate(chain.joints):
            assert np.allclose(_link_matrix(page, k), expected[joint.child].homogeneous, atol=1e-5)
        page.locator("#model-panel").screenshot(path=artifact("slider.png"))
        assert errors == []


def test_a_simulation_runs_and_plays(opened, design):
    with served("serve", design) as (url, _):
        page, errors = opened(url)
        form = page.locator("#simulate")
        form.locator("select[name=task]").select_option("step")
        form.locator("input[name=duration_s]").fill("1")
        page.locator("#run").click()
        page.wait_for_selector("#metrics tr[data-metric=rms_angle_error_rad]", timeout=SIMULATION_TIMEOUT_MS)
        assert "simulated 1 s of step" in page.locator("#sim-status").inner_text()
        page.wait_for_function("document.querySelectorAll('#sim-plots img').length === 3 && "
                               "Array.from(document.querySelectorAll('#sim-plots img')).every((i) => i.naturalWidth > 0)",
                               timeout=UPDATE_TIMEOUT_MS)
        page.wait_for_function("studio.playedFrames > 10", timeout=UPDATE_TIMEOUT_MS)
        frames = page.evaluate("studio.frames.length")
        assert frames > 20
        seen = {page.evaluate("document.getElementById('frame').textContent")}
        page.wait_for_function(f"document.getElementById('frame').textContent !== {next(iter(seen))!r}")
        page.locator("#simulate-panel").screenshot(path=artifact("simulation.png"))
        assert errors == []


def test_view_serves_the_3d_panel_with_sliders_and_sweeps(opened, design):
    with served("view", design, "--seconds", "120") as (url, _):
        assert url.startswith("http://127.0.0.1:")
        page, errors = opened(url)
        assert page.evaluate("document.body.className") == "mode-view"
        assert page.locator("#sliders input[type=range]").count() == 3
        assert not page.locator("#laminate-panel").is_visible()
        page.wait_for_function("studio.playedFrames > 10", timeout=UPDATE_TIMEOUT_MS)  # the sweep
        page.locator("#slider-0").fill("-20")
        assert page.evaluate("studio.playing") is None
        assert page.evaluate("studio.q[0]") == pytest.approx(np.radians(-20), abs=2e-3)
        page.screenshot(path=artifact("view.png"))
        assert errors == []
