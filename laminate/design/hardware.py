"""The design's optional ``hardware:`` section: the bench a laminate is driven from.

An Arduino running StandardFirmata, unmodified (docs/model.md §8, "The bench"), reads each joint's two
liquid-metal angle sensors and two pouch pressure sensors on its analog inputs (and, on a
calibration rig, a reference angle), and drives each pouch's pump through a PWM pin and a
low-side switch from the pump supply (thesis 2.2: 6 V pumps at 12 V). Counts become the model's
volts by the ADC reference; the current source and amplifier gain of each sensor's conditioning
(thesis Fig. 6) give the trace's resistance. Lengths and angles as everywhere in YAML (mm, deg);
pressure in psi, the unit of the thesis's sensor and of every identified map.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pydantic import Field, model_validator

from laminate.design.errors import LocatedProblems
from laminate.design.stack import Strict
from laminate.design.suggest import did_you_mean

BoardName = Literal["arduino_mega", "arduino_uno"]
AnalogPin = str
ANALOG_PIN_PATTERN = r"^A([0-9]|1[0-5])$"

# StandardFirmata's analog message (0xE0 | pin) addresses pins 0-15 only; pyFirmata2, the host's
# client, writes PWM with it and has no extended-analog write.
ANALOG_MESSAGE_MAX_PIN = 15
ADC_FULL_SCALE_COUNTS = 1023  # the AVR's 10-bit ADC: counts 0..1023 over [0, reference)
PWM_FULL_SCALE = 255  # analogWrite's 8 bits
FIRMATA_BAUD = 57600  # StandardFirmata's Firmata.begin(57600)
BITS_PER_BYTE_ON_WIRE = 10  # 8N1: start, 8 data, stop
ANALOG_MESSAGE_BYTES = 3
# Honeywell ABPDANT015PGAA5 (thesis 2.2): 0-15 psi gauge, analog, 5 V supply, output 10 % to 90 %
# of the supply over the range.
ABP_OFFSET_V = 0.5
ABP_V_PER_PSI = 4.0 / 15.0
ABP_RANGE_PSI = 15.0
# Thesis Fig. 6 gives the circuit, not its values. **Assumption**: a 10 mA source through a few
# ohms of EGaIn trace, amplified 50x, puts the model's 0.5-3.6 V sensor signal (docs/model.md §8)
# on 1-7 ohm traces, the range of 10 mm EGaIn channels.
DEFAULT_CURRENT_SOURCE_MA = 10.0
DEFAULT_AMPLIFIER_GAIN = 50.0
# A calibration rig's single-turn 300 degree potentiometer across the 5 V reference, centred at
# 0 deg (assumption: the thesis measured angles by camera).
DEFAULT_REFERENCE_ZERO_V = 2.5
DEFAULT_REFERENCE_V_PER_DEG = 5.0 / 300.0
# pyFirmata2 waits this long after opening the port for the board's auto-reset (its own
# BOARD_SETUP_WAIT_TIME): the bootloader, then StandardFirmata blinking its version for ~2 s.
DEFAULT_RESET_WAIT_S = 5.0


@dataclass(frozen=True)
class BoardPins:
    """What StandardFirmata's Boards.h says about a board's pins."""

    total_pins: int
    digital: frozenset[int]
    """IS_PIN_DIGITAL"""
    analog_first_pin: int
    """the pin number of A0"""
    analog_count: int
    pwm: frozenset[int]
    """digitalPinHasPWM"""
    i2c: frozenset[int]
    serial: tuple[tuple[int, int], ...] = ()
    """(pin, resolution byte of PIN_MODE_SERIAL) of the board's extra UARTs"""

    def analog_pin(self, channel: int) -> int:
        return self.analog_first_pin + channel


BOARDS: dict[str, BoardPins] = {
    # Boards.h, __AVR_ATmega2560__: 70 pins, A0 = 54, PWM on 2-13 and 44-46, I2C on 20 and 21,
    # UARTs 1-3 on 14-19 (RES_TX3 = 7, RES_RX3 = 6, ..., RES_RX1 = 2)
    "arduino_mega": BoardPins(70, frozenset(range(2, 70)), 54, 16, frozenset([*range(2, 14), 44, 45, 46]),
                              frozenset({20, 21}), ((14, 7), (15, 6), (16, 5), (17, 4), (18, 3), (19, 2))),
    # Boards.h, __AVR_ATmega328P__ with 6 analog inputs: 20 pins, A0 = 14
    "arduino_uno": BoardPins(20, frozenset(range(2, 20)), 14, 6, frozenset({3, 5, 6, 9, 10, 11}), frozenset({18, 19})),
}


def analog_channel(name: str) -> int:
    """``"A3"`` -> 3."""
    return int(name[1:])


class Reference(Strict):
    """A reference angle on the joint (a calibration rig's potentiometer or an encoder with an
    analog output), read on an analog input."""

    pin: AnalogPin = Field(pattern=ANALOG_PIN_PATTERN, description="analog input, A0-A15")
    zero_v: float = Field(default=DEFAULT_REFERENCE_ZERO_V, ge=0, le=50, description="output at 0 degrees, V")
    v_per_deg: float = Field(default=DEFAULT_REFERENCE_V_PER_DEG,
                             description="output per degree of joint angle, V/deg (negative if it turns the other way)")

    @model_validator(mode="after")
    def _has_slope(self) -> Reference:
        if self.v_per_deg == 0:
            raise LocatedProblems([("v_per_deg must be non-zero", ("v_per_deg",))])
        return self


class JointWiring(Strict):
    """Where one joint's sensors and pumps are wired: top (pouch 0) first, then bottom."""

    angle_pins: tuple[AnalogPin, AnalogPin] = Field(description="analog inputs of the top and bottom liquid-metal sensors")
    pressure_pins: tuple[AnalogPin, AnalogPin] = Field(description="analog inputs of the top and bottom pouch pressure sensors")
    pump_pins: tuple[int, int] = Field(description="PWM pins driving the top and bottom pumps")
    reference: Reference | None = Field(default=None, description="a reference angle channel (calibration rig), optional")


class AngleConditioning(Strict):
    """Each liquid-metal sensor is the load of a constant-current source, its voltage amplified
    for the ADC (thesis Fig. 6): the amplifier's output is the sensor voltage of eq (8)."""

    current_source_ma: float = Field(default=DEFAULT_CURRENT_SOURCE_MA, gt=0, le=1000,
                                     description="current through each sensor, mA")
    amplifier_gain: float = Field(default=DEFAULT_AMPLIFIER_GAIN, gt=0, le=1e5,
                                  description="voltage gain of each sensor's amplifier")


class PressureSensors(Strict):
    """Every pouch's pressure sensor: a linear analog output (default: Honeywell ABPDANT015PGAA5)."""

    offset_v: float = Field(default=ABP_OFFSET_V, ge=0, le=50, description="output at 0 psi gauge, V")
    v_per_psi: float = Field(default=ABP_V_PER_PSI, gt=0, le=100, description="output per psi, V/psi")
    range_psi: float = Field(default=ABP_RANGE_PSI, gt=0, le=1000, description="full-scale pressure, psi")


class Hardware(Strict):
    """The bench: board, link, conditioning, wiring per joint and the safety limits of ``run``."""

    board: BoardName = Field(default="arduino_mega", description="the Arduino running StandardFirmata")
    port: str | None = Field(default=None, description="serial port, e.g. /dev/ttyACM0 (laminate run --port overrides)")
    baud: int = Field(default=FIRMATA_BAUD, gt=0, le=2_000_000, description="serial baud rate (StandardFirmata: 57600)")
    sampling_interval_ms: int = Field(default=10, ge=1, le=1000,
                                      description="Firmata sampling interval: the analog inputs are reported, and the host's "
                                                  "loop runs, this often, ms")
    supply_v: float = Field(default=12.0, gt=0, le=48, description="pump supply switched by the PWM pins, V (the thesis: 12 V)")
    adc_reference_v: float = Field(default=5.0, gt=0, le=5.5, description="the ADC's reference voltage, V")
    angle_sensors: AngleConditioning = Field(default_factory=AngleConditioning)
    pressure_sensors: PressureSensors = Field(default_factory=PressureSensors)
    link_timeout_ms: int = Field(default=250, ge=10, le=10_000,
                                 description="no sample for this long is a lost link: every pump to 0 V, ms")
    reset_wait_s: float = Field(default=DEFAULT_RESET_WAIT_S, ge=0, le=60,
                                description="wait after opening the port for the board's auto-reset, s")
    limit_margin_deg: float = Field(default=5.0, ge=0, le=90,
                                    description="an angle this far outside the joint limits stops run, degrees")
    gravity_direction: tuple[float, float, float] = Field(
        default=(0.0, 0.0, -1.0),
        description="how the laminate is mounted: gravity in the fabrication frame (z out of the top face); "
                    "(0, 0, -1) lies flat, top up",
    )
    joints: dict[str, JointWiring] = Field(description="wiring of every joint, by joint name")

    @model_validator(mode="after")
    def _pins(self) -> Hardware:
        problems = wiring_problems(self)
        if problems:
            raise LocatedProblems(problems)
        return self

    @property
    def pins(self) -> BoardPins:
        return BOARDS[self.board]

    def analog_channels(self) -> list[int]:
        """Every analog channel read, ascending (StandardFirmata reports them in this order)."""
        used = []
        for wiring in self.joints.values():
            names = [*wiring.angle_pins, *wiring.pressure_pins] + ([wiring.reference.pin] if wiring.reference else [])
            used += [analog_channel(n) for n in names]
        return sorted(used)

    def burst_s(self) -> float:
        """Time one sampling interval's analog messages take on the wire, s."""
        return len(self.analog_channels()) * ANALOG_MESSAGE_BYTES * BITS_PER_BYTE_ON_WIRE / self.baud


def _pin_problems(hw: Hardware, name: str, wiring: JointWiring) -> list[tuple[str, tuple[str | int, ...]]]:
    board = hw.pins
    loc = ("joints", name)
    out: list[tuple[str, tuple[str | int, ...]]] = []
    analog: list[tuple[str, str | int, str]] = [("angle_pins", i, p) for i, p in enumerate(wiring.angle_pins)]
    analog += [("pressure_pins", i, p) for i, p in enumerate(wiring.pressure_pins)]
    if wiring.reference is not None:
        analog.append(("reference", "pin", wiring.reference.pin))
    for field, index, name_of_pin in analog:
        channel = analog_channel(name_of_pin) if name_of_pin[:1] == "A" and name_of_pin[1:].isdigit() else -1
        if not 0 <= channel < board.analog_count:
            out.append((f"{name_of_pin}: the {hw.board} has analog inputs A0-A{board.analog_count - 1}", loc + (field, index)))
    for index, pin in enumerate(wiring.pump_pins):
        where = loc + ("pump_pins", index)
        if pin in (0, 1):
            out.append((f"pin {pin} carries the USB serial link to the host; drive the pumps from a PWM pin", where))
        elif pin not in board.pwm:
            out.append((f"pin {pin} cannot drive a pump: PWM pins of the {hw.board} are {_ranges(board.pwm)}", where))
        elif pin > ANALOG_MESSAGE_MAX_PIN:
            out.append((f"pin {pin} has PWM, but StandardFirmata's analog write reaches pins 0-{ANALOG_MESSAGE_MAX_PIN} only "
                        "(the host library has no extended-analog write); "
                        f"use one of {_ranges(board.pwm, ANALOG_MESSAGE_MAX_PIN)}", where))
    return out


def _ranges(pins: frozenset[int], upto: int | None = None) -> str:
    chosen = sorted(p for p in pins if upto is None or p <= upto)
    runs: list[list[int]] = []
    for p in chosen:
        if runs and p == runs[-1][-1] + 1:
            runs[-1].append(p)
        else:
            runs.append([p])
    return ", ".join(f"{r[0]}-{r[-1]}" if len(r) > 2 else ", ".join(map(str, r)) for r in runs)


def wiring_problems(hw: Hardware) -> list[tuple[str, tuple[str | int, ...]]]:
    """Every pin that does not exist, cannot do its job or is used twice; a sampling interval
    the link cannot carry."""
    out: list[tuple[str, tuple[str | int, ...]]] = []
    seen: dict[int, str] = {}
    board = hw.pins
    for name, wiring in hw.joints.items():
        found = _pin_problems(hw, name, wiring)
        out += found
        if found:
            continue
        uses: list[tuple[int, str, tuple[str, str | int]]] = [
                (board.analog_pin(analog_channel(p)), f"A{analog_channel(p)}", (f, i))
                for f, pins in (("angle_pins", wiring.angle_pins), ("pressure_pins", wiring.pressure_pins))
                for i, p in enumerate(pins)]
        if wiring.reference is not None:
            uses.append((board.analog_pin(analog_channel(wiring.reference.pin)), wiring.reference.pin, ("reference", "pin")))
        uses += [(p, f"pin {p}", ("pump_pins", i)) for i, p in enumerate(wiring.pump_pins)]
        for pin, label, sub in uses:
            what = f"joint {name!r} {sub[0]}"
            if pin in seen:
                out.append((f"{label} is already used by {seen[pin]}", ("joints", name) + sub))
            seen[pin] = what
    if not out:
        burst_ms = hw.burst_s() * 1e3
        if burst_ms >= hw.sampling_interval_ms:
            n = len(hw.analog_channels())
            out.append((f"{n} analog inputs take {burst_ms:.1f} ms to report at {hw.baud} baud, longer than the "
                        f"{hw.sampling_interval_ms} ms sampling interval: raise sampling_interval_ms to at least "
                        f"{int(burst_ms) + 1}", ("sampling_interval_ms",)))
    if not any(hw.gravity_direction):
        out.append(("gravity_direction must be a non-zero vector", ("gravity_direction",)))
    return out


def hardware_problems(hw: Hardware, joint_names: list[str]) -> list[tuple[str, tuple[str | int, ...]]]:
    """Problems between the hardware section and the design's joints (field paths relative to
    the design): every joint wired, no wiring for a joint that does not exist."""
    out: list[tuple[str, tuple[str | int, ...]]] = []
    for name in hw.joints:
        if name not in joint_names:
            out.append((f"no joint {name!r} in the design{did_you_mean(name, joint_names)}; "
                        f"its joints are {', '.join(joint_names)}",
                        ("hardware", "joints", name)))
    missing = [n for n in joint_names if n not in hw.joints]
    if missing:
        out.append((f"joint(s) {', '.join(map(repr, missing))} have no wiring: every joint needs angle_pins, "
                    "pressure_pins and pump_pins", ("hardware", "joints")))
    return out


def calibration_advice(hw: Hardware, joint_names: list[str]) -> str | None:
    """What to do when joints have no reference channel (their sensor lines and limits cannot be
    measured against a true angle), in the chain's order ``joint_names``; None when every joint
    has one. One reference moved from joint to joint, base first (each joint calibrated carries
    its own lines into the next one's fits), or the design's values as given."""
    missing = [n for n in joint_names if n in hw.joints and hw.joints[n].reference is None]
    if not missing:
        return None
    free = hw.pins.analog_count - len(hw.analog_channels())
    where = (f"{free} analog input(s) are free: wire one reference channel there" if free else
             f"all {hw.pins.analog_count} analog inputs of the {hw.board} are in use: free one for a reference channel "
             "(a calibration run needs only the joint it calibrates: its four inputs and the reference)")
    return (f"joint(s) {', '.join(missing)} have no reference channel; {where} and move it from joint to joint in "
            f"this order: {', '.join(missing)} (probe, experiment and identify for each), or keep the design's "
            "sensor lines and limits as given")
