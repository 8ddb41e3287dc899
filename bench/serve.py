"""Benchmark: ``laminate serve``'s latency from saving the design file to the page showing it.

For the shipped 3-DOF design and a generated 20-joint chain (``chain_data`` of tests/design_examples.py,
the chain ``bench/build.py`` times), each in a temporary copy: start ``laminate serve --port 0``,
open its page in the system's Chromium (playwright), then save the file N times, each a real edit
(the base link 0.1 mm longer, then back), and read when the page shows each update (the page
records it, ``window.studio.updates``). Prints the median and 90th percentile beside the issue's
targets, and the server's median time per build stage (``timings_s`` of the page's state) with
the CPU time of its rebuild (on a shared machine the wall times grow with the load; the CPU time
is what a save costs on an idle one).

Run: .venv/bin/python bench/serve.py [N]   (default N = 12)
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the design generators (test support)

import yaml
from playwright.sync_api import Page, sync_playwright

from design_examples import chain_data

REPO = Path(__file__).resolve().parents[1]
# (label, the design's text, target median s: issue 20)
CASES = (
    ("3-DOF", (REPO / "designs" / "manipulator_3dof.yaml").read_text(), 0.5),
    ("20-joint chain", yaml.safe_dump(chain_data(20), sort_keys=False), 1.5),
)
EDITS = 12
PAUSE_S = 0.4
"""Between a page update and the next save: a person does not save faster."""
TIMEOUT_MS = 60_000


def _edit(text: str, k: int) -> str:
    """The design with its first ``length_mm`` 0.1 mm longer on odd ``k`` (as given on even)."""
    match = re.search(r"length_mm: ([0-9.]+)", text)
    assert match, "no length_mm in the design"
    value = float(match.group(1)) + (0.1 if k % 2 else 0.0)
    return text[: match.start(1)] + f"{value:g}" + text[match.end(1):]


def _start(design: Path) -> tuple[subprocess.Popen[str], str]:
    proc = subprocess.Popen([sys.executable, "-m", "laminate", "serve", str(design), "--port", "0"],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    line = proc.stdout.readline()
    match = re.match(r"studio: (http://\S+)", line)
    if not match:
        proc.kill()
        raise SystemExit(f"laminate serve did not start: {line!r} {proc.communicate()[1]}")
    return proc, match.group(1)


def _measure(page: Page, design: Path, text: str, edits: int) -> tuple[list[float], list[float], list[dict[str, float]]]:
    """Seconds from each save to the page showing it (the drawing, rules and tables; then the 3-D
    model too), and the server's stage times of each."""
    latencies, scenes, stages = [], [], []
    for k in range(1, edits + 1):
        sha = page.evaluate("studio.state.view.content_sha256")
        saved = time.time()
        design.write_text(_edit(text, k), encoding="utf-8")
        # the edit shown, not a half-written file's error (a save can reach the server in two events)
        page.wait_for_function(f"studio.version === studio.state.version && !studio.state.failure && "
                               f"studio.state.view.content_sha256 !== {sha!r}", timeout=TIMEOUT_MS)
        entry = page.evaluate("studio.updates[studio.updates.length - 1]")
        latencies.append(entry["landed_ms"] / 1000.0 - saved)
        scenes.append(entry["scene_landed_ms"] / 1000.0 - saved)
        time.sleep(PAUSE_S)
        state = page.evaluate("fetch('/api/state').then((r) => r.json())")
        stages.append({**state["view"]["timings_s"], **state["made_s"], "build CPU": state["build_cpu_s"]})
    return latencies, scenes, stages


def _p90(values: list[float]) -> float:
    return statistics.quantiles(values, n=10, method="inclusive")[-1]


def main() -> None:
    edits = int(sys.argv[1]) if len(sys.argv) > 1 else EDITS
    load_before = os.getloadavg()[0]
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise SystemExit("Chromium not found: apt-get install chromium")
    rows = []
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        for label, text, target in CASES:
            design = Path(tmp) / label.replace(" ", "_") / "design.yaml"
            design.parent.mkdir()
            design.write_text(text, encoding="utf-8")
            proc, url = _start(design)
            try:
                page = browser.new_page(viewport={"width": 1400, "height": 1000})
                page.goto(url)
                page.wait_for_function("window.studio && studio.version >= 1", timeout=TIMEOUT_MS)
                latencies, scenes, stages = _measure(page, design, text, edits)
                page.close()
            finally:
                proc.send_signal(signal.SIGINT)
                proc.wait(timeout=30)
            medians = {k: statistics.median(s.get(k, 0.0) for s in stages) for k in stages[-1]}
            rows.append((label, latencies, scenes, target, medians))
        browser.close()
    print(f"save -> page updated (drawing, design rules, joints), {edits} edits each, s; then the 3-D model too")
    print(f"{'design':<16} {'median':>7} {'p90':>7} {'min':>7} {'max':>7} {'target':>7} {'':<4}  "
          f"{'3-D median':>10} {'3-D p90':>8}")
    for label, latencies, scenes, target, _ in rows:
        median = statistics.median(latencies)
        print(f"{label:<16} {median:7.3f} {_p90(latencies):7.3f} {min(latencies):7.3f} {max(latencies):7.3f} "
              f"{target:7.2f} {'ok' if median <= target else 'OVER':<4}  "
              f"{statistics.median(scenes):10.3f} {_p90(scenes):8.3f}")
    print("\nserver stages, median s (the pictures and the scene are made when the page asks for them)")
    for label, _, _, _, stage in rows:
        cpu = stage.pop("build CPU")
        print(f"{label:<16} " + " ".join(f"{k} {v:.3f}" for k, v in stage.items()) + f"; rebuild CPU {cpu:.3f}")
    print(f"load average {load_before:.1f} before, {os.getloadavg()[0]:.1f} after (the machine has {os.cpu_count()} CPUs)")


if __name__ == "__main__":
    main()
