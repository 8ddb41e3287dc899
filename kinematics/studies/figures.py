"""The reproduction's figures, in the style of thesis Figs. 8, 10 and 12, and its comparisons."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from kinematics.studies.results import THESIS_TABLE3, Reproduction
from kinematics.view import joint_plots as jp


def write_figures(rep: Reproduction, out: Path) -> dict[str, str]:
    """Write every figure ``rep`` has the runs for into ``out``; figure key -> file name."""
    s = rep.settings
    figs: dict[str, str] = {}
    out.mkdir(parents=True, exist_ok=True)
    if "estimator" in rep.runs:
        figs["fig8"] = jp.plot_estimation(rep.runs["estimator"], out / "fig08_estimation.png",
                                          "Estimation on an open-loop pressure sweep (cf. thesis Fig. 8)",
                                          show_desired=False).name
    for f in s.ch4_freqs_hz:
        key = f"ch4_{f:g}Hz"
        if key in rep.runs:
            figs[f"fig10_{f:g}"] = jp.plot_estimation(rep.runs[key], out / f"fig10_angle_control_{f:g}Hz.png",
                                                      f"Chapter 4 angle control, {f:g} Hz (cf. thesis Fig. 10)").name
    panels = [("(a) step to [pi/3, 1]", rep.runs["step"])] if "step" in rep.runs else []
    for i, f in enumerate(s.table3_freqs_hz):
        panels.append((f"({'bcdefgh'[i]}) {f:g} Hz sine, k_des = 1 N m/rad", rep.runs[f"ch5_{f:g}Hz"]))
    figs["fig12"] = jp.plot_fig12(panels, out / "fig12_hierarchical.png").name
    freqs = [r.freq_hz for r in rep.beyond]
    floor = {r.freq_hz: r.floor_angle_rad for r in rep.floor}
    series: dict[str, Sequence[float | None]] = {
        "thesis Table 3": [THESIS_TABLE3.get(f, (None,))[0] for f in freqs],
        "chapter 5 (ours)": [r.ch5_angle_rad for r in rep.beyond],
        "preview inverse": [r.preview_angle_rad for r in rep.beyond],
        "voltage-limited floor": [floor.get(f) for f in freqs],
    }
    figs["trend"] = jp.plot_trend(freqs, series, out / "table3_trend.png").name
    for f in (1.0, 2.0):
        if f"preview_{f:g}Hz" in rep.runs and f"ch5_{f:g}Hz" in rep.runs:
            runs = [("chapter 5", rep.runs[f"ch5_{f:g}Hz"]), ("preview inverse", rep.runs[f"preview_{f:g}Hz"])]
            if f in rep.floors:
                runs.append(("floor (optimal V)", rep.floors[f].run))
            figs[f"beyond_{f:g}"] = jp.plot_comparison(
                runs, out / f"beyond_{f:g}Hz.png",
                f"{f:g} Hz sine, {math.degrees(s.amplitude_rad):g} deg, {s.stiffness_nm_per_rad:g} N m/rad").name
    if "step_preview" in rep.runs:
        figs["step_cmp"] = jp.plot_comparison([("chapter 5", rep.runs["step"]), ("preview inverse", rep.runs["step_preview"])],
                                              out / "step_comparison.png", "Step to [pi/3, 1]").name
    return figs
