"""Executable ``gyems_emulator``: simulated X8 Pro motors behind a simulated slcan USB adapter on a pty.

``gyems_emulator --ids 1-4 --protocol v3 [--link /tmp/ttyCAN]``: prints the pty's path; ``gyems_driver``
opens it with ``interface:=slcan channel:=<pty>``.
"""

from __future__ import annotations

import argparse

from biped_sim_bridge.devices.pty_device import parse_ids, serve_until_signal
from biped_sim_bridge.devices.slcan_adapter import SlcanAdapter
from biped_sim_bridge.devices.x8pro_motors import MotorSet

__all__ = ["main"]


def main(args: list[str] | None = None) -> None:
    """Serve simulated X8 Pro motors behind an slcan adapter on a pty until SIGINT/SIGTERM."""
    parser = argparse.ArgumentParser(prog="gyems_emulator", description="Simulated X8 Pro motors on an slcan pty")
    parser.add_argument("--ids", default="1-4", help="motor ids, e.g. 1-4 (default)")
    parser.add_argument("--protocol", choices=("v2", "v3"), default="v3")
    parser.add_argument("--link", default=None, help="also make this symlink to the pty (e.g. /tmp/ttyCAN)")
    parser.add_argument("--fault-rate", type=float, default=0.0, help="probability of a random fault per reply")
    parser.add_argument("--seed", type=int, default=0)
    ns = parser.parse_args(args)
    motors = MotorSet.with_ids(parse_ids(ns.ids), ns.protocol, fault_rate=ns.fault_rate,
                               seed=ns.seed)
    adapter = SlcanAdapter(motors)
    serve_until_signal(adapter, ns.link, f"gyems_emulator: {len(motors.motors)} X8 Pro ({ns.protocol}) behind slcan")


if __name__ == "__main__":
    main()
