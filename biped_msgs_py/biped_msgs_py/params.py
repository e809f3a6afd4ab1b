"""Declare ROS parameters with descriptors (description with units, ranges, read-only, choices).

Every node declares its parameters through :func:`declare_parameters`, so ``ros2 param describe``
shows units and ranges and out-of-range sets are refused by rclpy itself. String parameters with a
fixed set of values get a set-parameters check that refuses anything else.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.node import Node

__all__ = ["Param", "declare_parameters"]


@dataclass(frozen=True)
class Param:
    """One parameter: name, default, description (with units) and optional range or choices."""

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    read_only: bool = False
    choices: Sequence[str] | None = None

    def descriptor(self) -> ParameterDescriptor:
        """Build the ``ParameterDescriptor`` rclpy enforces."""
        d = ParameterDescriptor(description=self.description, read_only=self.read_only)
        if self.choices is not None:
            d.additional_constraints = "one of: " + ", ".join(self.choices)
        if self.low is not None and self.high is not None:
            if isinstance(self.default, bool):
                raise TypeError(f"{self.name}: a bool takes no range")
            if isinstance(self.default, int):
                d.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=0)]
            else:
                d.floating_point_range = [
                    FloatingPointRange(from_value=float(self.low), to_value=float(self.high), step=0.0)]
        return d


def declare_parameters(node: Node, params: Sequence[Param]) -> dict[str, Any]:
    """Declare ``params`` on ``node`` and return their current values by name.

    Raises ``ValueError`` when a value given at start-up (``--ros-args -p``) is outside the choices.
    Later sets outside the choices are refused by a set-parameters callback.
    """
    values = {}
    choices = {p.name: tuple(p.choices) for p in params if p.choices is not None}
    for p in params:
        values[p.name] = node.declare_parameter(p.name, p.default, p.descriptor()).value
        if p.name in choices and values[p.name] not in choices[p.name]:
            raise ValueError(f"parameter {p.name}={values[p.name]!r} is not one of {choices[p.name]}")

    if choices:
        def _check(changes) -> SetParametersResult:
            for c in changes:
                if c.name in choices and c.value not in choices[c.name]:
                    return SetParametersResult(
                        successful=False, reason=f"{c.name} must be one of {choices[c.name]}")
            return SetParametersResult(successful=True)

        node.add_on_set_parameters_callback(_check)
    return values
