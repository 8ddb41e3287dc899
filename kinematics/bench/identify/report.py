"""``identify.md`` and the plots of data against the fitted model."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from kinematics.bench.identify.fit import DEG, JointIdentification
from kinematics.bench.identify.stats import Estimate
from kinematics.bench.model import BenchModel
from kinematics.view.figures import new_figure, save_figure

DESIGN_KEYS = {  # identified key -> (JointParams fields summed, to the key's unit)
    "c_k0_nm_per_rad_psi": (("c_k0_nm_per_rad_psi",), 1.0), "c_k1_nm_per_rad_psi": (("c_k1_nm_per_rad_psi",), 1.0),
    "c_b_sum_nms_per_rad_psi": (("c_b0_nms_per_rad_psi", "c_b1_nms_per_rad_psi"), 1.0),
    "theta_min_deg": (("theta_min_rad",), DEG), "theta_max_deg": (("theta_max_rad",), DEG),
}


def _row(key: str, e: Estimate, before: float | None = None) -> str:
    old = f"{before:.5g}" if before is not None else ""
    err = f"{e.stderr:.2g}" if math.isfinite(e.stderr) else "not identified"
    return f"| `{key}` | {e.value:.5g} | {err} | {old} |"


def report_text(model: BenchModel, results: list[JointIdentification], logs: list[str]) -> str:
    lines = [f"# Identification of {model.design.name}", "",
             f"From {len(logs)} log(s): {', '.join(logs)}. Standard errors are HAC (Newey-West) ones: a time "
             "series' residuals are not independent. `c_b_sum_nms_per_rad_psi` is the damping's sum c_b0 + c_b1: "
             "the split between the pouches is not identified (`--write` keeps the design's split).", ""]
    for r, joint in zip(results, model.joints, strict=True):
        lines += [f"## Joint {r.name}", "", "| value | fitted | standard error | design |", "|---|---|---|---|"]
        for key, e in r.values.items():
            fields, scale = DESIGN_KEYS[key]
            lines.append(_row(key, e, sum(getattr(joint, f) for f in fields) * scale))
        s = r.static
        lines += ["", f"Static map (1)/(5): {s.samples} quasi-static samples, residual {s.residual_rad * DEG:.2f} deg RMS; "
                      f"ratio c1/c0 = {s.ratio.value:.4g} ± {s.ratio.stderr:.2g}; the known loads "
                      + (f"give the scale to {s.c_k0.stderr / s.c_k0.value:.1%}." if math.isfinite(s.c_k0.stderr)
                         else "do not give the scale.")]
        if r.dynamic is not None:
            d = r.dynamic
            lines.append(f"Transients (4): {d.windows} windows, residual {d.residual_rad * DEG:.2f} deg RMS; scale on the static "
                         f"c_k {d.scale.value:.4g} ± {d.scale.stderr:.2g}; c_b0 + c_b1 {d.c_b_sum.value:.4g} ± "
                         f"{d.c_b_sum.stderr:.2g}.")
        else:
            lines.append("Transients (4): no step of this joint's pumps away from its limits: c_b from the static map alone.")
        if r.sensors is not None:
            lines += ["", "| sensor value | fitted | standard error |", "|---|---|---|"]
            lines += [_row(k, e)[:-3] + "|" for k, e in r.sensors.values().items()]
            lines.append(f"Sensor residual {r.sensors.residual_v * 1e3:.1f} mV RMS over {r.sensors.samples} samples.")
        else:
            lines.append("No reference channel: the sensor lines are taken as given.")
        if r.pump_map is not None:
            a, se = r.pump_map.a_p, r.pump_map.stderr
            lines += ["", f"Pump map (7), psi/V, from {r.pump_map.plateaus} plateaus "
                          f"(residual {r.pump_map.residual_psi:.3f} psi): "
                          f"[[{a[0, 0]:.4g} ± {se[0, 0]:.1g}, {a[0, 1]:.3g} ± {se[0, 1]:.1g}], "
                          f"[{a[1, 0]:.3g} ± {se[1, 0]:.1g}, {a[1, 1]:.4g} ± {se[1, 1]:.1g}]]"]
        lines += ["", "| pump-channel (18)-(21) | top | bottom |", "|---|---|---|"]
        top, bottom = (c.values() for c in r.channels)
        for key in top:
            lines.append(f"| `{key}` | {top[key].value:.4g} ± {top[key].stderr:.2g} "
                         f"| {bottom[key].value:.4g} ± {bottom[key].stderr:.2g} |")
        lines += [f"Pump residuals {r.channels[0].residual_psi:.3f} / {r.channels[1].residual_psi:.3f} psi RMS. "
                  "A channel time constant near the sampling interval or below is not identifiable from these data.", ""]
    lines += ["Plots: `static.png` (angle against the static map), `transients.png` (the first windows against eq (4)), "
              "`sensors.png` (the sensor lines), `pump.png` (pressure against the pump model).", ""]
    return "\n".join(lines)


def write_plots(results: list[JointIdentification], out_dir: Path) -> list[str]:
    n = len(results)
    fig = new_figure(4.0 * n, 3.6)
    for ax, r in zip(np.atleast_1d(fig.subplots(1, n)), results, strict=True):
        measured, fitted = r.static.data
        ax.plot(measured * DEG, fitted * DEG, ".", ms=1.5)
        lim = [min(measured.min(), fitted.min()) * DEG, max(measured.max(), fitted.max()) * DEG]
        ax.plot(lim, lim, "k-", lw=0.8)
        ax.set_xlabel("measured angle (deg)")
        ax.set_ylabel("static map (deg)")
        ax.set_title(r.name)
    fig.tight_layout()
    save_figure(fig, out_dir / "static.png", dpi=110)
    fig = new_figure(9.0, 2.0 * n + 0.8)
    for ax, r in zip(np.atleast_1d(fig.subplots(n, 1)), results, strict=True):
        if r.dynamic is not None:
            for k, (meas, sim) in enumerate(r.dynamic.data[:3]):
                ax.plot(meas * DEG, f"C{k}", lw=1.0)
                ax.plot(sim * DEG, f"C{k}", ls="--", lw=0.8)
        ax.set_ylabel(f"{r.name} (deg)")
    fig.axes[0].set_title("transients: measured (solid) and eq (4) (dashed), by sample")
    fig.tight_layout()
    save_figure(fig, out_dir / "transients.png", dpi=110)
    fig = new_figure(9.0, 2.0 * n + 0.8)
    for ax, r in zip(np.atleast_1d(fig.subplots(n, 1)), results, strict=True):
        for side, c in enumerate(r.channels):
            t, p, sim = c.data
            ax.plot(t - t[0], p, f"C{side}", lw=0.8)
            ax.plot(t - t[0], sim, "k", ls="--", lw=0.6)
        ax.set_ylabel(f"{r.name} (psi)")
    fig.axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    save_figure(fig, out_dir / "pump.png", dpi=110)
    names = ["static.png", "transients.png", "pump.png"]
    if any(r.sensors is not None for r in results):
        names.append(_sensor_plot(results, out_dir))
    return names


def _sensor_plot(results: list[JointIdentification], out_dir: Path) -> str:
    fig = new_figure(4.0 * len(results), 3.6)
    theta = np.linspace(-math.pi / 2, math.pi / 2, 181)
    for ax, r in zip(np.atleast_1d(fig.subplots(1, len(results))), results, strict=True):
        s = r.sensors
        if s is None:
            continue
        th, v0, v1 = s.data
        ax.plot(th * DEG, v0, ".", color="C3", ms=1, alpha=0.3)
        ax.plot(th * DEG, v1, ".", color="C0", ms=1, alpha=0.3)
        neg, pos = np.minimum(theta, 0), np.maximum(theta, 0)
        top = s.ct2_v.value + s.ct1_v_per_rad.value * neg - s.compression_top_v_per_rad.value * pos
        bottom = s.cb2_v.value + s.cb1_v_per_rad.value * pos + s.compression_bottom_v_per_rad.value * neg
        ax.plot(theta * DEG, top, "C3", label="top Vs0")
        ax.plot(theta * DEG, bottom, "C0", label="bottom Vs1")
        ax.set_xlabel("angle (deg)")
        ax.set_ylabel("sensor (V)")
        ax.set_title(r.name)
        ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out_dir / "sensors.png", dpi=110)
    return "sensors.png"
