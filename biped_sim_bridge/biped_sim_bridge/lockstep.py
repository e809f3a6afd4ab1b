"""When a lock-stepped simulation stops for a command, and which command a stop takes (pure, no ROS).

A controller that acts on the state of an instant answers with a command stamped with that instant. The
simulation, in lock-step, stops at the first physics step at or after every multiple of ``period``
(the instants at which a timer of that period on the simulation's clock fires), publishes that
instant's state and clock, and waits until the command stamped with that instant (or an unstamped one)
arrives; nothing else moves it on, so how long the controller takes never changes what the robot does.
Commands stamped with any other instant are stale (their stop has passed) and are dropped.

Times are integer nanoseconds, the same numbers the messages carry, so a stop and a stamp compare
exactly. :meth:`LockStep.consume` ends the present stop without a command (a reset of the robot: the
next stop is the next multiple).

When the period is not a whole number of physics steps the stops fall on the steps in a pattern that
repeats every ``cycle`` stops (20 ms at 240 Hz: 5, 5, 5, 5, 4 steps apart, every fifth stop on a multiple
of 0.1 s); :attr:`LockStep.aligned` marks the stops where it starts again (and the bridge's publications
with it, see :func:`step_cycle`), so a run restarted there meets the same pattern as one started at t = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Generic, TypeVar

__all__ = ["LockStep", "Offer", "step_cycle"]

C = TypeVar("C")


def step_cycle(period: float, physics_rate: float, publish_every: int = 1) -> int:
    """Stops after which the steps between stops repeat, and with them what is published at each step.

    The pattern of steps between stops repeats every ``d`` stops, ``d`` the denominator of ``period *
    physics_rate``; a bridge that publishes on every ``publish_every``-th step (the least common multiple of its
    publication periods, in steps) meets the same publications again only where the step count is a multiple of
    that too. A trial started at such a stop samples the robot at the same instants as one started at t = 0.
    """
    ratio = (Fraction(period).limit_denominator(10**6) * Fraction(physics_rate).limit_denominator(10**6)
             ).limit_denominator(1000)
    if publish_every < 1:
        raise ValueError(f"publish_every must be a positive number of steps, not {publish_every}")
    steps = ratio.numerator  # physics steps in ratio.denominator stops
    return ratio.denominator * (publish_every // math.gcd(steps, publish_every))


class Offer:
    """What :meth:`LockStep.offer` did with a command."""

    TAKEN = "taken"        # the command of the present stop
    QUEUED = "queued"      # unstamped, between stops: kept for the next stop
    STALE = "stale"        # stamped for an instant that is not the present stop: dropped


@dataclass
class LockStep(Generic[C]):
    """Stop schedule and command matching.

    Parameters
    ----------
    period_ns
        Lock-step period in ns (> 0).
    cycle
        Stops after which the pattern of physics steps between them repeats (see :func:`step_cycle`).
    """

    period_ns: int
    cycle: int = 1
    next_ns: int = field(init=False)
    stop_ns: int | None = field(init=False, default=None)
    commands: list[C] = field(init=False, default_factory=list)
    queued: C | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        if self.period_ns <= 0 or self.cycle < 1:
            raise ValueError("the lock-step period must be positive and the cycle at least 1")
        self.next_ns = self.period_ns  # the first stop: the first step at or after one period

    @property
    def at_stop(self) -> bool:
        """Whether the simulation is at a stop (waiting for, or holding, its command)."""
        return self.stop_ns is not None

    @property
    def ready(self) -> bool:
        """At a stop with its command in hand: the simulation may apply it and move on."""
        return self.stop_ns is not None and bool(self.commands)

    @property
    def aligned(self) -> bool:
        """At a stop where the pattern of steps between stops starts again (stop index a multiple of ``cycle``)."""
        return self.stop_ns is not None and self.stop_ns // self.period_ns % self.cycle == 0

    def is_stop(self, t_ns: int) -> bool:
        """Whether the step that has just reached ``t_ns`` is a stop."""
        return t_ns >= self.next_ns

    def arrive(self, t_ns: int) -> None:
        """Enter the stop at ``t_ns``; an unstamped command queued since the last stop becomes its command."""
        self.stop_ns = t_ns
        self.next_ns = (t_ns // self.period_ns + 1) * self.period_ns
        self.commands = [] if self.queued is None else [self.queued]
        self.queued = None

    def offer(self, command: C, stamp_ns: int) -> str:
        """A command stamped ``stamp_ns`` (0: unstamped) arrived; return an :class:`Offer` value."""
        if self.stop_ns is not None and stamp_ns in (0, self.stop_ns):
            self.commands.append(command)
            return Offer.TAKEN
        if self.stop_ns is None and stamp_ns == 0:
            self.queued = command
            return Offer.QUEUED
        return Offer.STALE

    def leave(self) -> list[C]:
        """Leave the stop; return its commands, in arrival order."""
        taken, self.commands, self.stop_ns = self.commands, [], None
        return taken

    def consume(self) -> None:
        """End the present stop (if any) without applying a command, and forget a queued one."""
        self.stop_ns, self.commands, self.queued = None, [], None
