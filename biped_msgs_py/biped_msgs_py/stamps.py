"""Conversions between seconds (float) and ``builtin_interfaces`` time stamps."""

from __future__ import annotations

from builtin_interfaces.msg import Time

__all__ = ["from_time", "to_time"]


def to_time(seconds: float) -> Time:
    """Return a ``builtin_interfaces/Time`` for ``seconds`` >= 0 (rounded to the nanosecond)."""
    ns = round(seconds * 1e9)
    if ns < 0:
        raise ValueError(f"time stamps must not be negative: {seconds}")
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def from_time(stamp: Time) -> float:
    """Return a ``builtin_interfaces/Time`` in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9
