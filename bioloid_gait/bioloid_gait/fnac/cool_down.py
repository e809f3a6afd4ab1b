"""When the robot rests between FNAC trials: the servos' temperatures against two thresholds (pure, no ROS).

An AX-12A shuts itself down at its temperature limit (70 degC as shipped) and a Bioloid's knees reach it after a
few minutes of trials back to back, as the simulated servos do (their thermal model:
:mod:`biped_sim_bridge.devices.ax12_bus`). A person running the paper's trials carries the robot back between
them; FNAC running them unattended must rest it the same way, torque off, before a shutdown ends the session:
before a trial, a servo above ``above`` degC starts a rest that lasts until every servo is at or below ``to``.
The temperatures are what the driver reports on ``/diagnostics`` (``temperature_c`` of each servo's status).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["CoolDown"]


@dataclass
class CoolDown:
    """The servos' latest temperatures and the rest rule.

    Parameters
    ----------
    above
        A servo hotter than this (degC) before a trial makes the robot rest first (0: never).
    to
        The rest lasts until every servo is at or below this (degC).
    """

    above: float = 60.0
    to: float = 50.0
    temperatures: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.above) and math.isfinite(self.to)) or self.above < 0 or self.to < 0:
            raise ValueError("cool-down temperatures must be finite and >= 0 (degC)")
        if self.above > 0 and self.to > self.above:
            raise ValueError(f"the rest must end cooler ({self.to} degC) than it starts ({self.above} degC)")

    def observe(self, name: str, celsius: float) -> None:
        """A servo's reading (non-finite ones, a servo not read yet, are ignored)."""
        if math.isfinite(celsius):
            self.temperatures[name] = float(celsius)

    def hottest(self) -> tuple[str, float] | None:
        """The hottest servo and its temperature, ``None`` before any reading."""
        if not self.temperatures:
            return None
        name = max(self.temperatures, key=self.temperatures.__getitem__)
        return name, self.temperatures[name]

    def needs_rest(self) -> bool:
        """Before a trial: whether a servo is hotter than :attr:`above`."""
        hot = self.hottest()
        return self.above > 0 and hot is not None and hot[1] > self.above

    def rested(self) -> bool:
        """During a rest: whether every servo is at or below :attr:`to`."""
        hot = self.hottest()
        return hot is None or hot[1] <= self.to
