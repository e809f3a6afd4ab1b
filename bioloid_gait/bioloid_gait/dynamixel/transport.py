"""Byte transports for the Dynamixel bus: a real serial port (or a pty) and an in-memory pipe.

A transport only moves bytes; framing and timeouts of whole packets live in :mod:`.bus`. A port that
disappears raises :class:`TransportError` from every call, never blocks forever.
"""

from __future__ import annotations

import os
import select
import threading
import time
from abc import ABC, abstractmethod

__all__ = ["PipeTransport", "SerialTransport", "Transport", "TransportError"]


class TransportError(OSError):
    """The port is gone or unusable (unplugged adapter, closed pty)."""


class Transport(ABC):
    """What the bus client needs from a byte link."""

    @abstractmethod
    def write(self, data: bytes) -> None:
        """Send ``data``."""

    @abstractmethod
    def read(self, timeout: float) -> bytes:
        """Return the bytes that arrive within ``timeout`` s (``b""`` if none); never blocks longer."""

    @abstractmethod
    def reset_input(self) -> None:
        """Drop bytes received but not read yet."""

    @abstractmethod
    def close(self) -> None:
        """Release the port; safe to call twice."""

    def __enter__(self) -> Transport:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class SerialTransport(Transport):
    """A serial port through pyserial (USB2Dynamixel, U2D2, FTDI cables; a pty's slave path works too).

    Parameters
    ----------
    port
        Device path, e.g. ``/dev/ttyUSB0``.
    baud_rate
        Bits per second (AX-12A default 1,000,000).
    """

    def __init__(self, port: str, baud_rate: int = 1_000_000) -> None:
        import serial  # imported here so that the pure modules never need pyserial

        self._serial_mod = serial
        try:
            self.ser = serial.Serial(port, baud_rate, timeout=0, write_timeout=0.1)
        except (serial.SerialException, OSError) as exc:
            raise TransportError(f"cannot open {port}: {exc}") from exc
        self.low_latency = False
        try:  # FTDI: the 16 ms default latency timer costs more than the servos do
            self.ser.set_low_latency_mode(True)
            self.low_latency = True
        except (AttributeError, OSError, ValueError, NotImplementedError):
            pass  # a pty or an adapter without the ioctl: see the README's udev rule
        self.port = port

    def write(self, data: bytes) -> None:
        """Send ``data``."""
        try:
            self.ser.write(data)
        except (self._serial_mod.SerialException, OSError) as exc:
            raise TransportError(f"{self.port}: write failed: {exc}") from exc

    def read(self, timeout: float) -> bytes:
        """Bytes arriving within ``timeout`` s."""
        try:
            ready, _, _ = select.select([self.ser.fileno()], [], [], max(0.0, timeout))
            if not ready:
                return b""
            data = os.read(self.ser.fileno(), 4096)
        except (self._serial_mod.SerialException, OSError, ValueError, TypeError) as exc:
            raise TransportError(f"{self.port}: read failed: {exc}") from exc
        if not data:
            raise TransportError(f"{self.port}: port closed")
        return data

    def reset_input(self) -> None:
        """Drop unread input."""
        try:
            self.ser.reset_input_buffer()
        except (self._serial_mod.SerialException, OSError) as exc:
            raise TransportError(f"{self.port}: {exc}") from exc

    def close(self) -> None:
        """Close the port."""
        try:
            self.ser.close()
        except (self._serial_mod.SerialException, OSError):
            pass


class PipeTransport(Transport):
    """In-memory link to a device model in the same process (unit tests): ``device(bytes) -> bytes``.

    ``device`` is called with each write and returns what the device answers; the answer is readable
    at once. Closing it (``unplug``) makes every later call raise :class:`TransportError`.
    """

    def __init__(self, device) -> None:
        self.device = device
        self._rx = bytearray()
        self._cond = threading.Condition()
        self.closed = False

    def write(self, data: bytes) -> None:
        """Hand ``data`` to the device; its answer becomes readable."""
        if self.closed:
            raise TransportError("pipe closed")
        answer = self.device(bytes(data))
        with self._cond:
            self._rx += answer
            self._cond.notify_all()

    def read(self, timeout: float) -> bytes:
        """The device's pending answer, waiting up to ``timeout`` s."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while not self._rx:
                if self.closed:
                    raise TransportError("pipe closed")
                left = deadline - time.monotonic()
                if left <= 0:
                    return b""
                self._cond.wait(left)
            data, self._rx = bytes(self._rx), bytearray()
            return data

    def reset_input(self) -> None:
        """Drop unread input."""
        with self._cond:
            self._rx.clear()

    def close(self) -> None:
        """Unplug: later calls raise."""
        self.closed = True
