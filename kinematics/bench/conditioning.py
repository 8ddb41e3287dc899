"""Analog counts to the model's quantities and back: the one place the bench's signal chain is
written down (thesis Fig. 6, docs/model.md §8 "The bench").

- Angle sensors: the amplifier's output is the sensor voltage of eq (8), so counts become volts
  by the ADC reference alone; the current source and gain give the trace's resistance.
- Pressure sensors: linear, ``V = offset + v_per_psi P`` (gauge; a reading below the offset is
  0 psi: the transducer reads no vacuum, as in the simulator).
- Reference angle: linear, ``V = zero + v_per_deg theta``.

The AVR's ADC gives ``floor(V 1024 / V_ref)`` clipped to 0..1023; the host reads a count as the
centre of its bin, ``(n + 1/2) V_ref / 1024``, so quantisation adds no bias. Pressures in psi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from laminate.design.hardware import ADC_FULL_SCALE_COUNTS, Hardware, analog_channel

ADC_BINS = ADC_FULL_SCALE_COUNTS + 1


@dataclass(frozen=True)
class JointChannels:
    """One joint's analog channels (A-numbers) and its reference's transfer, if it has one."""

    angle: tuple[int, int]
    pressure: tuple[int, int]
    pumps: tuple[int, int]
    reference: int | None
    reference_zero_v: float = 0.0
    reference_v_per_rad: float = 1.0


@dataclass(frozen=True)
class Conditioning:
    """The hardware section's signal chain as numbers (V, A, psi, rad)."""

    adc_reference_v: float
    current_a: float
    amplifier_gain: float
    pressure_offset_v: float
    pressure_v_per_psi: float
    joints: tuple[JointChannels, ...]

    # --- host: counts -> quantities ----------------------------------------------------------

    def volts(self, counts: npt.ArrayLike) -> np.ndarray:
        """ADC counts -> volts at the pin, the centre of each count's bin, V."""
        return (np.asarray(counts, dtype=float) + 0.5) * (self.adc_reference_v / ADC_BINS)

    def pressure_psi(self, volts: np.ndarray) -> np.ndarray:
        """Pressure-sensor volts -> gauge pressure, psi (never below 0)."""
        return np.maximum((np.asarray(volts, dtype=float) - self.pressure_offset_v) / self.pressure_v_per_psi, 0.0)

    def reference_rad(self, joint: int, volts: float) -> float:
        j = self.joints[joint]
        return (volts - j.reference_zero_v) / j.reference_v_per_rad

    def sensor_ohm(self, volts: np.ndarray) -> np.ndarray:
        """Angle-sensor volts -> the EGaIn trace's resistance, ohm."""
        return np.asarray(volts, dtype=float) / (self.amplifier_gain * self.current_a)

    # --- emulator: quantities -> counts ----------------------------------------------------

    def counts(self, volts: float) -> int:
        """Volts at a pin -> the ADC's count (0..1023)."""
        n = math.floor(volts * ADC_BINS / self.adc_reference_v)
        return 0 if n < 0 else (ADC_FULL_SCALE_COUNTS if n > ADC_FULL_SCALE_COUNTS else n)

    def pressure_volts(self, p_psi: float) -> float:
        return self.pressure_offset_v + self.pressure_v_per_psi * p_psi

    def reference_volts(self, joint: int, theta_rad: float) -> float:
        j = self.joints[joint]
        return j.reference_zero_v + j.reference_v_per_rad * theta_rad


def conditioning_of(hw: Hardware, joint_names: list[str]) -> Conditioning:
    """The signal chain of ``hw`` with the joints in ``joint_names`` order (the chain's)."""
    joints = []
    for name in joint_names:
        w = hw.joints[name]
        ref = w.reference
        joints.append(JointChannels(
            angle=(analog_channel(w.angle_pins[0]), analog_channel(w.angle_pins[1])),
            pressure=(analog_channel(w.pressure_pins[0]), analog_channel(w.pressure_pins[1])),
            pumps=(w.pump_pins[0], w.pump_pins[1]),
            reference=analog_channel(ref.pin) if ref is not None else None,
            reference_zero_v=ref.zero_v if ref is not None else 0.0,
            reference_v_per_rad=ref.v_per_deg * 180.0 / math.pi if ref is not None else 1.0,
        ))
    s, p = hw.angle_sensors, hw.pressure_sensors
    return Conditioning(hw.adc_reference_v, s.current_source_ma * 1e-3, s.amplifier_gain, p.offset_v, p.v_per_psi,
                        tuple(joints))
