"""What a run measured about its own loop: rate, jitter, latency, the link's round trip."""

from __future__ import annotations

from typing import Any

import numpy as np

from laminate.hardware import ANALOG_MESSAGE_BYTES, BITS_PER_BYTE_ON_WIRE, Hardware

PWM_MESSAGE_BYTES = 3  # an analog message per pump pin


def _ms(values: np.ndarray, q: float | None = None) -> float | None:
    if values.size == 0:
        return None
    return float((np.median(values) if q is None else np.quantile(values, q)) * 1e3)


def timing_metrics(record: Any, round_trip_s: list[float], hw: Hardware) -> dict[str, Any]:
    """Loop rate and period statistics from the times the frames reached the host, the latency from a frame's
    last byte to its PWM written, the firmware query's round trip, and what the baud alone costs
    (the analog burst, one PWM message per pump)."""
    t = np.asarray(record.received_s, dtype=float)
    periods = np.diff(t)
    latency = np.asarray(record.latency_s, dtype=float)
    pumps = 2 * len(hw.joints)
    return {
        "sampling_interval_ms": hw.sampling_interval_ms,
        "frames": int(t.size),
        "missed_frames": int(record.missed),
        "loop_rate_hz": float((t.size - 1) / (t[-1] - t[0])) if t.size > 1 and t[-1] > t[0] else None,
        "period_ms": {"median": _ms(periods), "p99": _ms(periods, 0.99),
                      "max": float(periods.max() * 1e3) if periods.size else None,
                      "std": float(periods.std() * 1e3) if periods.size else None},
        "host_latency_ms": {"median": _ms(latency), "p99": _ms(latency, 0.99),
                            "max": float(latency.max() * 1e3) if latency.size else None},
        "round_trip_ms": {"median": _ms(np.asarray(round_trip_s)), "probes": len(round_trip_s)},
        "wire_ms": {
            "analog_burst": hw.burst_s() * 1e3,
            "pwm_messages": pumps * PWM_MESSAGE_BYTES * BITS_PER_BYTE_ON_WIRE / hw.baud * 1e3,
            "one_analog_message": ANALOG_MESSAGE_BYTES * BITS_PER_BYTE_ON_WIRE / hw.baud * 1e3,
        },
    }
