"""Gyems / MyActuator X8 Pro over CAN: codec, motor chain, simulated motors and adapter."""
