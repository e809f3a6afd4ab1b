"""Dynamixel AX-12A over Protocol 1.0: codec, transports, bus client, servo chain, simulated bus."""
