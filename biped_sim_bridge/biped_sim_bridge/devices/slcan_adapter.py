"""A simulated USB-serial CAN adapter (LAWICEL/slcan ASCII protocol) on a pty, with X8 Pro motors behind it.

python-can's virtual bus does not cross processes; a real user may have an slcan adapter (CANable,
USBtin, ...), so the motors are served behind one: the driver runs with ``interface:=slcan
channel:=<pty>``. Frames to the motors arrive as ``tIIILDD...`` + CR, replies go back the same way;
``S``, ``O``, ``L``, ``C``, ``V``, ``N``, ``F`` are answered as an adapter does. The ``gyems_emulator`` tool
(:mod:`agh_biped_control.tools.gyems_emulator`) serves one from the command line.
"""

from __future__ import annotations

import os
import select
import time

from biped_sim_bridge.devices.pty_device import PtyDevice
from biped_sim_bridge.devices.x8pro_motors import MotorSet

__all__ = ["SlcanAdapter"]


class SlcanAdapter(PtyDevice):
    """Serves ``motors`` behind an slcan adapter on a pty; :attr:`port` is the path to open."""

    def __init__(self, motors: MotorSet) -> None:
        super().__init__("slcan-pty")
        self.motors = motors
        self.open = False
        self.start()

    def _answer(self, line: str) -> bytes:
        if not line:
            return b""
        c = line[0]
        if c in "SsC":
            self.open = self.open and c != "C"
            return b"\r"
        if c in "OL":
            self.open = True
            return b"\r"
        if c == "V":
            return b"V1013\r"
        if c == "N":
            return b"NA123\r"
        if c == "F":
            return b"F00\r"
        if c == "t" and self.open and len(line) >= 5:
            try:
                arb, dlc = int(line[1:4], 16), int(line[4])
                data = bytes.fromhex(line[5:5 + 2 * dlc])
            except ValueError:
                return b"\a"
            out = b""
            with self.motors.lock:
                replies = self.motors.handle(arb, data, time.monotonic())
            for rid, reply, delay, error in replies:
                if error:
                    continue  # slcan carries no error frames
                if delay:
                    time.sleep(delay)
                out += f"t{rid:03X}{len(reply)}{reply.hex().upper()}\r".encode()
            return out
        return b"\a"

    def serve(self) -> None:
        """Answer slcan lines; frames go to the motors."""
        buf = b""
        while not self.stopped:
            try:
                ready, _, _ = select.select([self.master], [], [], 0.002)
            except (OSError, ValueError):
                return
            if not ready:
                with self.motors.lock:
                    self.motors.step(time.monotonic())
                continue
            try:
                buf += os.read(self.master, 4096)
            except OSError:
                return
            while b"\r" in buf:
                line, buf = buf.split(b"\r", 1)
                answer = self._answer(line.decode(errors="replace"))
                if self.motors.unplugged:
                    self.unplug()
                    return
                if answer:
                    try:
                        os.write(self.master, answer)
                    except OSError:
                        return
