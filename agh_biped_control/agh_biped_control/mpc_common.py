"""What the two gait MPCs share: the result of one cycle, solve statistics, the OSQP status check."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import osqp

__all__ = ["MpcResult", "QpStats", "solved"]


def solved(result) -> bool:
    """True only for OSQP's ``solved`` status (inaccurate, infeasible or iteration limit are failures)."""
    return result.info.status_val == osqp.SolverStatus.OSQP_SOLVED


@dataclass
class MpcResult:
    """One MPC cycle.

    Attributes
    ----------
    ok
        The QP was solved; otherwise the shifted previous plan is returned.
    status
        OSQP's status text.
    zmp_velocity
        The input to apply now, per axis (x, y): the ZMP velocity in m/s (IS-MPC) or the CoM jerk in
        m/s^3 (standard MPC).
    com
        Predicted states ``(n + 1, 2, 3)``: per axis (IS-MPC) ``x_c, xd_c, x_z`` or (standard)
        ``x_c, xd_c, xdd_c``.
    solve_ms
        Wall time of the solve in ms.
    iterations
        OSQP iterations.
    """

    ok: bool
    status: str
    zmp_velocity: np.ndarray
    com: np.ndarray
    solve_ms: float
    iterations: int


@dataclass
class QpStats:
    """Solve times (ms), iteration counts and failures over a run."""

    times_ms: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    failures: int = 0

    def add(self, ms: float, iters: int, ok: bool) -> None:
        """Count one solve."""
        self.times_ms.append(ms)
        self.iterations.append(iters)
        self.failures += 0 if ok else 1

    def summary(self) -> dict[str, float | int]:
        """``p50_ms``, ``p99_ms``, ``max_ms``, ``iters_mean``, ``failures`` (and ``solves``)."""
        t = np.asarray(self.times_ms) if self.times_ms else np.zeros(1)
        return {"p50_ms": round(float(np.percentile(t, 50)), 4), "p99_ms": round(float(np.percentile(t, 99)), 4),
                "max_ms": round(float(t.max()), 4),
                "iters_mean": round(float(np.mean(self.iterations)) if self.iterations else 0.0, 2),
                "failures": self.failures, "solves": len(self.times_ms)}
