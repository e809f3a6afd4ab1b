"""Serve a :class:`~.emulator.SimulatedBus` on a pseudo-terminal, with the timing of the real bus.

The driver opens the pty's slave path like a USB adapter. Timing model: bytes take 10 bits each at the
baud rate on the half-duplex bus (instructions and replies queue behind each other), each servo waits
its return delay (register 5, 2 us per unit), and replies reach the host only at the next tick of
the adapter's USB latency timer (FTDI: 16 ms by default, 1 ms when tuned; see the README). A pty does
not enforce baud timing itself, so the server delays the replies.

Executable ``dxl_emulator``: ``dxl_emulator --ids 1-18 [--link /tmp/ttyDXL] [--fault-rate 0.01]``.
"""

from __future__ import annotations

import argparse
import math
import os
import select
import time

from bioloid_gait.dynamixel.emulator import AX12, SimulatedBus
from bioloid_gait.dynamixel.protocol import Addr
from biped_msgs_py.pty_device import PtyDevice, parse_ids, serve_until_signal

__all__ = ["PtyBus", "main"]


class PtyBus(PtyDevice):
    """A simulated bus behind a pty; :attr:`port` is the path to open.

    Parameters
    ----------
    bus
        The servos.
    latency_timer
        USB latency timer of the modelled adapter in s (0: none).
    physics_step
        Longest interval between two updates of the servo models in s.
    """

    def __init__(self, bus: SimulatedBus, *, latency_timer: float = 0.001, physics_step: float = 0.002) -> None:
        super().__init__("dxl-pty")
        self.bus = bus
        self.latency_timer = latency_timer
        self.physics_step = physics_step
        self.start()

    def _release_time(self, t: float) -> float:
        if self.latency_timer <= 0:
            return t
        return math.ceil(t / self.latency_timer) * self.latency_timer

    def serve(self) -> None:
        """Answer instructions with the modelled timing."""
        pending: list[tuple[float, bytes]] = []
        last = time.monotonic()
        bus_free = last
        while not self.stopped:
            now = time.monotonic()
            wait = self.physics_step if not pending else max(0.0, min(self.physics_step, pending[0][0] - now))
            try:
                ready, _, _ = select.select([self.master], [], [], wait)
            except (OSError, ValueError):
                return
            now = time.monotonic()
            self.bus.step(now - last)
            last = now
            if ready:
                try:
                    data = os.read(self.master, 4096)
                except OSError:
                    data = b""
                bus_free = max(bus_free, now) + self.bus.byte_time(len(data))
                for reply in self.bus.receive(data):
                    done = bus_free + reply.delay
                    bus_free = done
                    pending.append((self._release_time(done), reply.data))
                pending.sort(key=lambda p: p[0])
                if self.bus.unplugged:
                    self.unplug()
                    return
            while pending and pending[0][0] <= time.monotonic():
                try:
                    os.write(self.master, pending.pop(0)[1])
                except OSError:
                    return


def main(args: list[str] | None = None) -> None:
    """Serve simulated AX-12A servos on a pty until SIGINT/SIGTERM."""
    parser = argparse.ArgumentParser(prog="dxl_emulator", description="Simulated AX-12A bus on a pty")
    parser.add_argument("--ids", default="1-18", help="servo ids, e.g. 1-18 or 1,2,3 (default: 1-18)")
    parser.add_argument("--link", default=None, help="also make this symlink to the pty (e.g. /tmp/ttyDXL)")
    parser.add_argument("--latency-timer", type=float, default=0.001, help="adapter latency timer, s")
    parser.add_argument("--return-delay", type=int, default=0, help="register 5 of every servo (2 us units)")
    parser.add_argument("--fault-rate", type=float, default=0.0, help="probability of a random fault per reply")
    parser.add_argument("--seed", type=int, default=0)
    ns = parser.parse_args(args)
    bus = SimulatedBus(servos={i: AX12(i) for i in parse_ids(ns.ids)}, fault_rate=ns.fault_rate, seed=ns.seed)
    for servo in bus.servos.values():
        servo.table[Addr.RETURN_DELAY] = ns.return_delay
    server = PtyBus(bus, latency_timer=ns.latency_timer)
    serve_until_signal(server, ns.link, f"dxl_emulator: {len(bus.servos)} AX-12A")


if __name__ == "__main__":
    main()
