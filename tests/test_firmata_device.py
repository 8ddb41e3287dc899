"""The emulator's device side speaks StandardFirmata 2.5 as the sketch does (firmata/arduino's
StandardFirmata.ino, Firmata library; firmata/protocol's protocol.md), checked byte by byte and
through pyFirmata2's own parser."""

from __future__ import annotations

from pyfirmata2.util import pin_list_to_board_dict, two_byte_iter_to_str

from kinematics.bench.firmata_device import (
    ANALOG,
    END_SYSEX,
    OUTPUT,
    PWM,
    START_SYSEX,
    StandardFirmata,
)
from laminate.design.hardware import BOARDS

MEGA = BOARDS["arduino_mega"]


def board(read=lambda channel: 100 + channel):
    device = StandardFirmata(MEGA, read)
    device.boot()
    return device


def take(device) -> bytes:
    out = bytes(device.out)
    device.out.clear()
    return out


def sysex(payload: bytes) -> bytes:
    return bytes([START_SYSEX]) + payload + bytes([END_SYSEX])


def test_boot_reports_protocol_version_and_firmware_then_resets_every_pin():
    device = board()
    out = take(device)
    assert out[:3] == bytes([0xF9, 2, 5])
    assert out[3:5] == bytes([START_SYSEX, 0x79]) and out[5:7] == bytes([2, 5]) and out[-1] == END_SYSEX
    assert two_byte_iter_to_str(out[7:-1]) == "StandardFirmata.ino"
    assert all(device.mode[p] == ANALOG for p in range(54, 70))
    assert all(device.mode[p] == OUTPUT for p in range(2, 54))
    assert device.analog_reporting == 0 and device.sampling_interval_ms == 19


def test_version_and_firmware_queries():
    device = board()
    take(device)
    device.feed(bytes([0xF9]))
    assert take(device) == bytes([0xF9, 2, 5])
    device.feed(sysex(bytes([0x79])))
    assert two_byte_iter_to_str(take(device)[4:-1]) == "StandardFirmata.ino"


def test_capability_response_per_pin_as_the_sketch_writes_it():
    device = board()
    take(device)
    device.feed(sysex(bytes([0x6B])))
    out = take(device)
    assert out[:2] == bytes([START_SYSEX, 0x6C]) and out[-1] == END_SYSEX
    pins = out[2:-1].split(bytes([127]))[:-1]
    assert len(pins) == 70
    assert pins[0] == b"" and pins[1] == b""  # the USB serial pins
    assert pins[3] == bytes([0, 1, 0x0B, 1, 1, 1, 3, 8, 4, 14])  # input, pull-up, output, PWM 8-bit, servo
    assert pins[22] == bytes([0, 1, 0x0B, 1, 1, 1, 4, 14])
    assert pins[20].endswith(bytes([6, 1]))  # I2C
    assert pins[15].endswith(bytes([0x0A, 6]))  # RX3
    assert pins[54] == bytes([0, 1, 0x0B, 1, 1, 1, 2, 10, 4, 14])  # A0: analog 10-bit
    pwm = [i for i, p in enumerate(pins) if bytes([3, 8]) in p[::1] and p.index(bytes([3, 8])) % 2 == 0]
    assert sorted(pwm) == sorted(MEGA.pwm)
    # pyFirmata2's own reader finds the 16 analog inputs (its digital-pin check expects no
    # pull-up mode between input and output, which StandardFirmata 2.5 reports: hence the host
    # uses the library's fixed Mega layout)
    layout = pin_list_to_board_dict([list(p) + [127] for p in pins])
    assert len(layout["analog"]) == 16


def test_analog_mapping():
    device = board()
    take(device)
    device.feed(sysex(bytes([0x69])))
    out = take(device)
    mapping = out[2:-1]
    assert len(mapping) == 70
    assert list(mapping[54:]) == list(range(16)) and set(mapping[:54]) == {127}


def test_reporting_sampling_interval_and_order():
    device = board()
    take(device)
    device.feed(sysex(bytes([0x7A, 10, 0])))  # 10 ms
    assert device.sampling_interval_ms == 10
    device.feed(bytes([0xC3, 1, 0xC0, 1]))  # report A3 then A0: each sends its value at once
    assert take(device) == bytes([0xE3, 103, 0, 0xE0, 100, 0])
    assert not device.loop(10)  # "more than" the interval
    assert device.loop(11)
    assert take(device) == bytes([0xE0, 100, 0, 0xE3, 103, 0])  # ascending channel order
    device.feed(bytes([0xC3, 0]))
    device.loop(30)
    assert take(device) == bytes([0xE0, 100, 0])
    device.feed(sysex(bytes([0x7A, 0, 0])))
    assert device.sampling_interval_ms == 1  # MINIMUM_SAMPLING_INTERVAL


def test_pwm_write_pin_state_extended_analog_and_reset():
    device = board()
    take(device)
    device.feed(bytes([0xF4, 3, PWM, 0xE3, 200 & 0x7F, 200 >> 7]))
    assert device.mode[3] == PWM and device.pwm_duty(3) == 200 / 255
    device.feed(sysex(bytes([0x6D, 3])))
    assert take(device) == sysex(bytes([0x6E, 3, PWM, 200 & 0x7F, 200 >> 7]))
    device.feed(bytes([0xF4, 45, PWM]) + sysex(bytes([0x6F, 45, 255 & 0x7F, 255 >> 7])))
    assert device.pwm_duty(45) == 1.0
    device.feed(bytes([0xF4, 22, PWM]))  # no PWM on 22: the mode stays
    assert device.mode[22] == OUTPUT
    device.feed(bytes([0xF4, 3, OUTPUT]))  # leaving PWM drives the pin low
    assert device.pwm_duty(3) == 0.0
    device.feed(bytes([0xF4, 5, PWM, 0xE5, 100, 0, 0xFF]))  # SYSTEM_RESET
    assert device.pwm_duty(5) == 0.0 and device.mode[5] == OUTPUT


def test_a_command_byte_interrupts_a_half_message():
    device = board()
    take(device)
    device.feed(bytes([0xF4, 3, PWM, 0xE3, 50]))  # analog message cut short by ...
    device.feed(bytes([0xF9]))  # ... a version request
    assert take(device) == bytes([0xF9, 2, 5])
    assert device.state[3] == 0
