"""The device side of StandardFirmata 2.5.7, as the sketch and the Firmata library run it: the
byte parser of ``FirmataParser``, the callbacks of ``StandardFirmata.ino`` and the replies of
``FirmataMarshaller`` (firmata/arduino; the protocol is firmata/protocol's ``protocol.md``).

Pure state, no I/O: :meth:`StandardFirmata.feed` takes the bytes the host sent and queues the
replies in :attr:`StandardFirmata.out`; :meth:`StandardFirmata.loop` is one pass of the sketch's
``loop()`` at a given ``millis()``, queuing the analog reports when the sampling interval has
passed. Servos, I2C, serial passthrough and digital input reporting exist in the sketch but have
nothing wired to them on the bench: their pin modes are kept, their traffic acknowledged as the
sketch would, nothing more.
"""

from __future__ import annotations

from collections.abc import Callable

from laminate.design.hardware import BoardPins

# Message types and sysex commands (FirmataConstants.h)
ANALOG_MESSAGE = 0xE0
DIGITAL_MESSAGE = 0x90
REPORT_ANALOG = 0xC0
REPORT_DIGITAL = 0xD0
START_SYSEX = 0xF0
SET_PIN_MODE = 0xF4
SET_DIGITAL_PIN_VALUE = 0xF5
END_SYSEX = 0xF7
REPORT_VERSION = 0xF9
SYSTEM_RESET = 0xFF
ANALOG_MAPPING_QUERY = 0x69
ANALOG_MAPPING_RESPONSE = 0x6A
CAPABILITY_QUERY = 0x6B
CAPABILITY_RESPONSE = 0x6C
PIN_STATE_QUERY = 0x6D
PIN_STATE_RESPONSE = 0x6E
EXTENDED_ANALOG = 0x6F
SERVO_CONFIG = 0x70
STRING_DATA = 0x71
REPORT_FIRMWARE = 0x79
SAMPLING_INTERVAL = 0x7A
# Pin modes
INPUT, OUTPUT, ANALOG, PWM, SERVO, I2C, SERIAL, PULLUP = 0x00, 0x01, 0x02, 0x03, 0x04, 0x06, 0x0A, 0x0B
PIN_MODE_IGNORE = 0x7F
PROTOCOL_VERSION = (2, 5)  # FIRMATA_PROTOCOL_MAJOR/MINOR_VERSION
# Firmata.setFirmwareVersion(2, 5) names the sketch by __FILE__ past its last slash less ".cpp":
# the Arduino build compiles StandardFirmata.ino.cpp, so a real board reports "StandardFirmata.ino"
FIRMWARE = ("StandardFirmata.ino", 2, 5)
DEFAULT_SAMPLING_INTERVAL_MS = 19  # the sketch's samplingInterval
MINIMUM_SAMPLING_INTERVAL_MS = 1
PWM_RESOLUTION_BITS = 8  # DEFAULT_PWM_RESOLUTION
ANALOG_RESOLUTION_BITS = 10
SERVO_RESOLUTION_BITS = 14
MAX_DATA_BYTES = 64  # the parser's buffer; longer sysex payloads are dropped past it


def two_7bit(value: int) -> bytes:
    return bytes((value & 0x7F, (value >> 7) & 0x7F))


class StandardFirmata:
    """A board running StandardFirmata. ``read_adc(channel)`` gives analogRead of a channel."""

    def __init__(self, board: BoardPins, read_adc: Callable[[int], int]) -> None:
        self.board = board
        self.read_adc = read_adc
        self.out = bytearray()
        n = board.total_pins
        self.mode = [OUTPUT] * n
        self.state = [0] * n
        self.analog_reporting = 0
        self.report_ports = [0] * ((n + 7) // 8)
        self.sampling_interval_ms = DEFAULT_SAMPLING_INTERVAL_MS
        self.previous_millis = 0
        self._resetting = False
        self._command = 0
        self._channel = 0
        self._wait = 0
        self._data: list[int] = []
        self._sysex: list[int] | None = None

    # --- setup() and loop() ----------------------------------------------------------------

    def boot(self) -> None:
        """``setup()``: Firmata.begin sends the protocol version and the firmware, then the sketch
        resets every pin."""
        self.print_version()
        self.print_firmware()
        self.system_reset()

    def loop(self, millis: int) -> bool:
        """One pass of ``loop()`` after the input was processed: report the analog inputs whose
        reporting is on, in pin order, when more than the sampling interval has passed. Returns
        whether it sampled."""
        if millis - self.previous_millis <= self.sampling_interval_ms:
            return False
        self.previous_millis += self.sampling_interval_ms
        for pin in range(self.board.total_pins):
            if self._is_analog(pin) and self.mode[pin] == ANALOG:
                channel = pin - self.board.analog_first_pin
                if self.analog_reporting & (1 << channel):
                    self.send_analog(channel, self.read_adc(channel))
        return True

    def pwm_duty(self, pin: int) -> float:
        """Fraction of the time ``pin`` drives its output high: analogWrite's duty in PWM mode, the
        level in OUTPUT mode, 0 otherwise (an input leaves a pump's switch off)."""
        if self.mode[pin] == PWM:
            v = self.state[pin]
            # wiring_analog.c: 0 is LOW, 255 HIGH, anything else goes into an 8-bit compare register
            return 0.0 if v == 0 else (1.0 if v == 255 else (v & 0xFF) / 255.0)
        if self.mode[pin] == OUTPUT:
            return 1.0 if self.state[pin] else 0.0
        return 0.0

    # --- the parser (FirmataParser::parse) ----------------------------------------------------

    def feed(self, data: bytes) -> None:
        for byte in data:
            self._parse(byte)

    def _parse(self, byte: int) -> None:
        if self._sysex is not None:
            if byte == END_SYSEX:
                payload, self._sysex = self._sysex, None
                if payload:
                    self._sysex_message(payload[0], payload[1:])
            elif len(self._sysex) < MAX_DATA_BYTES:
                self._sysex.append(byte)
            return
        if self._wait > 0 and byte < 0x80:
            self._data.append(byte)
            self._wait -= 1
            if self._wait == 0:
                self._multibyte(self._command, self._channel, self._data)
            return
        command = byte & 0xF0 if byte < 0xF0 else byte
        self._channel = byte & 0x0F
        self._command = command
        self._data = []
        self._wait = 0
        if command in (ANALOG_MESSAGE, DIGITAL_MESSAGE, SET_PIN_MODE, SET_DIGITAL_PIN_VALUE):
            self._wait = 2
        elif command in (REPORT_ANALOG, REPORT_DIGITAL):
            self._wait = 1
        elif command == START_SYSEX:
            self._sysex = []
        elif command == SYSTEM_RESET:
            self.system_reset()
        elif command == REPORT_VERSION:
            self.print_version()

    def _multibyte(self, command: int, channel: int, d: list[int]) -> None:
        if command == ANALOG_MESSAGE:
            self.analog_write(channel, d[0] | (d[1] << 7))
        elif command == DIGITAL_MESSAGE:
            self.digital_write(channel, d[0] | (d[1] << 7))
        elif command == SET_PIN_MODE:
            self.set_pin_mode(d[0], d[1])
        elif command == SET_DIGITAL_PIN_VALUE:
            self.set_pin_value(d[0], d[1])
        elif command == REPORT_ANALOG:
            self.report_analog(channel, d[0])
        elif command == REPORT_DIGITAL:
            self.report_digital(channel, d[0])

    # --- the sketch's callbacks --------------------------------------------------------------

    def _is_analog(self, pin: int) -> bool:
        first = self.board.analog_first_pin
        return first <= pin < first + self.board.analog_count

    def _is_digital(self, pin: int) -> bool:
        return pin in self.board.digital

    def set_pin_mode(self, pin: int, mode: int) -> None:
        if pin >= self.board.total_pins or self.mode[pin] == PIN_MODE_IGNORE:
            return
        if self._is_analog(pin):
            self.report_analog(pin - self.board.analog_first_pin, 1 if mode == ANALOG else 0)
        self.state[pin] = 0
        board = self.board
        if mode == ANALOG and self._is_analog(pin):
            self.mode[pin] = ANALOG
        elif mode in (INPUT, PULLUP, OUTPUT, SERVO) and self._is_digital(pin):
            self.mode[pin] = mode
            if mode == PULLUP:
                self.state[pin] = 1
        elif mode == PWM and pin in board.pwm:
            self.mode[pin] = PWM  # analogWrite(pin, 0)
        elif mode == I2C and pin in board.i2c:
            self.mode[pin] = I2C
        elif mode == SERIAL:
            pass  # serialFeature.handlePinMode: no UART traffic is modelled
        elif mode not in (ANALOG, INPUT, PULLUP, OUTPUT, SERVO, PWM, I2C):
            self.send_string("Unknown pin mode")

    def analog_write(self, pin: int, value: int) -> None:
        if pin < self.board.total_pins and self.mode[pin] in (PWM, SERVO):
            self.state[pin] = value

    def digital_write(self, port: int, value: int) -> None:
        for bit in range(8):
            pin = port * 8 + bit
            if pin < self.board.total_pins and self._is_digital(pin) and self.mode[pin] in (OUTPUT, INPUT):
                self.state[pin] = 1 if value & (1 << bit) else 0

    def set_pin_value(self, pin: int, value: int) -> None:
        if pin < self.board.total_pins and self._is_digital(pin) and self.mode[pin] == OUTPUT:
            self.state[pin] = value

    def report_analog(self, channel: int, value: int) -> None:
        if channel >= self.board.analog_count:
            return
        if value == 0:
            self.analog_reporting &= ~(1 << channel)
        else:
            self.analog_reporting |= 1 << channel
            if not self._resetting:  # Firmata 2.4+: report the value at once
                self.send_analog(channel, self.read_adc(channel))

    def report_digital(self, port: int, value: int) -> None:
        if port < len(self.report_ports):
            self.report_ports[port] = value
            if value:  # outputPort(port, readPort(...), true): no input is wired, all read 0
                self.out += bytes((DIGITAL_MESSAGE | port, 0, 0))

    def system_reset(self) -> None:
        """``systemResetCallback``: analog pins to ANALOG, digital pins to OUTPUT (PWM off),
        reporting off. The sampling interval is left as it was, as in the sketch."""
        self._resetting = True
        self.report_ports = [0] * len(self.report_ports)
        for pin in range(self.board.total_pins):
            if self._is_analog(pin):
                self.set_pin_mode(pin, ANALOG)
            elif self._is_digital(pin):
                self.set_pin_mode(pin, OUTPUT)
        self.analog_reporting = 0
        self._resetting = False

    # --- sysex (sysexCallback and the library's own) ---------------------------------------

    def _sysex_message(self, command: int, argv: list[int]) -> None:
        if command == REPORT_FIRMWARE:
            self.print_firmware()
        elif command == STRING_DATA:
            pass  # the sketch attaches no string callback
        elif command == SAMPLING_INTERVAL and len(argv) > 1:
            self.sampling_interval_ms = max(argv[0] | (argv[1] << 7), MINIMUM_SAMPLING_INTERVAL_MS)
        elif command == EXTENDED_ANALOG and len(argv) > 1:
            value = argv[1] | ((argv[2] << 7) if len(argv) > 2 else 0) | ((argv[3] << 14) if len(argv) > 3 else 0)
            self.analog_write(argv[0], value)
        elif command == SERVO_CONFIG and len(argv) > 4 and self._is_digital(argv[0]):
            self.set_pin_mode(argv[0], SERVO)
        elif command == CAPABILITY_QUERY:
            self.out += bytes((START_SYSEX, CAPABILITY_RESPONSE)) + self._capabilities() + bytes((END_SYSEX,))
        elif command == PIN_STATE_QUERY and argv:
            self.out += self._pin_state(argv[0])
        elif command == ANALOG_MAPPING_QUERY:
            first = self.board.analog_first_pin
            mapping = bytes(p - first if self._is_analog(p) else 127 for p in range(self.board.total_pins))
            self.out += bytes((START_SYSEX, ANALOG_MAPPING_RESPONSE)) + mapping + bytes((END_SYSEX,))

    def _capabilities(self) -> bytes:
        serial = dict(self.board.serial)
        out = bytearray()
        for pin in range(self.board.total_pins):
            if self._is_digital(pin):
                out += bytes((INPUT, 1, PULLUP, 1, OUTPUT, 1))
            if self._is_analog(pin):
                out += bytes((ANALOG, ANALOG_RESOLUTION_BITS))
            if pin in self.board.pwm:
                out += bytes((PWM, PWM_RESOLUTION_BITS))
            if self._is_digital(pin):
                out += bytes((SERVO, SERVO_RESOLUTION_BITS))
            if pin in self.board.i2c:
                out += bytes((I2C, 1))
            if pin in serial:
                out += bytes((SERIAL, serial[pin]))
            out.append(127)
        return bytes(out)

    def _pin_state(self, pin: int) -> bytes:
        out = bytearray((START_SYSEX, PIN_STATE_RESPONSE, pin))
        if pin < self.board.total_pins:
            state = self.state[pin]
            out += bytes((self.mode[pin], state & 0x7F))
            if state & 0xFF80:
                out.append((state >> 7) & 0x7F)
            if state & 0xC000:
                out.append((state >> 14) & 0x7F)
        out.append(END_SYSEX)
        return bytes(out)

    # --- the marshaller ---------------------------------------------------------------------

    def send_analog(self, channel: int, value: int) -> None:
        self.out += bytes((ANALOG_MESSAGE | (channel & 0x0F),)) + two_7bit(value)

    def print_version(self) -> None:
        self.out += bytes((REPORT_VERSION, *PROTOCOL_VERSION))

    def print_firmware(self) -> None:
        name, major, minor = FIRMWARE
        chars = b"".join(two_7bit(ord(c)) for c in name)
        self.out += bytes((START_SYSEX, REPORT_FIRMWARE, major, minor)) + chars + bytes((END_SYSEX,))

    def send_string(self, text: str) -> None:
        self.out += bytes((START_SYSEX, STRING_DATA)) + b"".join(two_7bit(ord(c)) for c in text) + bytes((END_SYSEX,))
