"""A simulated USB-serial CAN adapter (LAWICEL/slcan ASCII protocol) on a pty, with X8 Pro motors behind it.

python-can's virtual bus does not cross processes; a real user may have an slcan adapter (CANable,
USBtin, ...), so the motors are served behind one: the driver runs with ``interface:=slcan
channel:=<pty>``. Frames to the motors arrive as ``tIIILDD...`` + CR, replies go back the same way;
``S``, ``O``, ``L``, ``C``, ``V``, ``N``, ``F`` are answered as an adapter does.

Executable ``gyems_emulator``: ``gyems_emulator --ids 1-4 --protocol v3 [--link /tmp/ttyCAN]``.
"""

from __future__ import annotations

import argparse
import os
import select
import signal
import threading
import time
import tty

from agh_biped_control.gyems.emulator import MotorSet

__all__ = ["SlcanAdapter", "main"]


class SlcanAdapter:
    """Serves ``motors`` behind an slcan adapter on a pty; :attr:`port` is the path to open."""

    def __init__(self, motors: MotorSet) -> None:
        self.motors = motors
        self.master, self._slave = os.openpty()
        tty.setraw(self.master)
        tty.setraw(self._slave)
        self.port = os.ttyname(self._slave)
        self.open = False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="slcan-pty", daemon=True)
        self._thread.start()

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
            for rid, reply, delay, error in self.motors.handle(arb, data, time.monotonic()):
                if error:
                    continue  # slcan carries no error frames
                if delay:
                    time.sleep(delay)
                out += f"t{rid:03X}{len(reply)}{reply.hex().upper()}\r".encode()
            return out
        return b"\a"

    def _run(self) -> None:
        buf = b""
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self.master], [], [], 0.002)
            except (OSError, ValueError):
                return
            if not ready:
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

    def unplug(self) -> None:
        """Close the adapter's side, as when the USB cable is pulled."""
        for fd in (self.master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass

    def close(self) -> None:
        """Stop serving; safe to call twice."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)
        self.unplug()


def main(args: list[str] | None = None) -> None:
    """Serve simulated X8 Pro motors behind an slcan adapter on a pty until SIGINT/SIGTERM."""
    parser = argparse.ArgumentParser(prog="gyems_emulator", description="Simulated X8 Pro motors on an slcan pty")
    parser.add_argument("--ids", default="1-4", help="motor ids, e.g. 1-4 (default)")
    parser.add_argument("--protocol", choices=("v2", "v3"), default="v3")
    parser.add_argument("--link", default=None, help="also make this symlink to the pty (e.g. /tmp/ttyCAN)")
    parser.add_argument("--fault-rate", type=float, default=0.0, help="probability of a random fault per reply")
    parser.add_argument("--seed", type=int, default=0)
    ns = parser.parse_args(args)
    lo, _, hi = ns.ids.partition("-")
    motors = MotorSet.with_ids(range(int(lo), int(hi or lo) + 1), ns.protocol, fault_rate=ns.fault_rate,
                               seed=ns.seed)
    adapter = SlcanAdapter(motors)
    if ns.link:
        if os.path.islink(ns.link):
            os.unlink(ns.link)
        os.symlink(adapter.port, ns.link)
    print(f"gyems_emulator: {len(motors.motors)} X8 Pro ({ns.protocol}) behind slcan on "
          f"{ns.link or adapter.port} ({adapter.port})", flush=True)
    stop = threading.Event()
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.set())
    stop.wait()
    adapter.close()
    if ns.link and os.path.islink(ns.link):
        os.unlink(ns.link)


if __name__ == "__main__":
    main()
