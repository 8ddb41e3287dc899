"""What a run measured about its own loop: rate, jitter, latency, the link's round trip."""

from __future__ import annotations

from typing import Any

import numpy as np

from laminate.design.hardware import ANALOG_MESSAGE_BYTES, BITS_PER_BYTE_ON_WIRE, Hardware

PWM_MESSAGE_BYTES = 3  # an analog message per pump pin


def _ms(values: np.ndarray, q: float | None = None) -> float | None:
    if values.size == 0:
        return None
    return float((np.median(values) if q is None else np.quantile(values, q)) * 1e3)


def board_rate_hz(board_t_s: np.ndarray) -> float | None:
    """Frames the loop took in per second of the board's own time (frame k sampled k intervals after
    the first, so a frame lost on the way lowers it), Hz. Not the frames over the host's clock: a loop
    that starts behind takes the queued frames in a burst, and counting that catch-up over host time
    reads faster than the board ever sent."""
    if board_t_s.size < 2 or board_t_s[-1] <= board_t_s[0]:
        return None
    return float((board_t_s.size - 1) / (board_t_s[-1] - board_t_s[0]))


def timing_metrics(record: Any, round_trip_s: list[float], hw: Hardware) -> dict[str, Any]:
    """The loop rate on the board's clock (:func:`board_rate_hz`), the answers sent per board second
    (frames that came in a bunch get one answer), period statistics from the times the frames reached
    the host, the latency from a frame's last byte to its PWM written, the firmware query's round trip,
    and what the baud alone costs (the analog burst, one PWM message per pump)."""
    t = np.asarray(record.received_s, dtype=float)
    board_t = np.asarray(record.t_s, dtype=float)
    periods = np.diff(t)
    latency = np.asarray(record.latency_s, dtype=float)
    pumps = 2 * len(hw.joints)
    span = float(board_t[-1] - board_t[0]) if board_t.size > 1 else 0.0
    return {
        "sampling_interval_ms": hw.sampling_interval_ms,
        "frames": int(t.size),
        "missed_frames": int(record.missed),
        "loop_rate_hz": board_rate_hz(board_t),
        "answers_per_s": float((latency.size - 1) / span) if span > 0 and latency.size > 1 else None,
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
