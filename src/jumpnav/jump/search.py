"""The highest sill the optimizer clears, by bisection on the sill height.

A sill counts as cleared only when IPOPT converges *and* the independent check passes. Solves
are warm-started from the closest cleared sill; a failed warm start is retried cold before the
sill is declared not cleared (a warm start that fails proves nothing).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from jumpnav.errors import ParameterError, SolveError
from jumpnav.jump.optimize import JumpResult, optimize_jump
from jumpnav.jump.options import JumpOptions
from jumpnav.jump.window import DEFAULT_DEPTH_M, DEFAULT_DISTANCE_M, Window
from jumpnav.robot.params import RobotParams


@dataclass
class MaxHeightResult:
    """Bisection result: highest cleared sill [m] (None if none), the trials, their count."""

    max_sill_m: float | None
    trials: list[tuple[float, bool, str]] = field(default_factory=list)
    solves: int = 0
    time_s: float = 0.0
    best: JumpResult | None = None


def max_sill_height(params: RobotParams, head_m: float = math.inf, depth_m: float = DEFAULT_DEPTH_M,
                    distance_m: float = DEFAULT_DISTANCE_M, options: JumpOptions | None = None,
                    tol_m: float = 0.01, lo_m: float = 0.05, hi_m: float = 0.60, progress=None) -> MaxHeightResult:
    """Bisect the sill height in [lo_m, hi_m] to ``tol_m``."""
    if not (0 < tol_m < 0.2):
        raise ParameterError(f"tolerance must be in (0, 0.2) m, got {tol_m}")
    if not (0 < lo_m < hi_m):
        raise ParameterError(f"need 0 < lo_m < hi_m, got {lo_m}, {hi_m}")
    if math.isfinite(head_m):
        hi_m = min(hi_m, head_m - 0.01)
        if hi_m <= lo_m:
            raise ParameterError(f"head {head_m} m leaves no room for a sill above {lo_m} m")
    options = options or JumpOptions(max_iter=800)
    out = MaxHeightResult(None)
    t0 = time.perf_counter()
    cleared: dict[float, JumpResult] = {}

    def trial(sill: float) -> bool:
        window = Window(sill_m=sill, head_m=head_m, depth_m=depth_m, distance_m=distance_m)
        near = min(cleared, key=lambda s: abs(s - sill)) if cleared else None
        attempts = ([cleared[near]] if near is not None else []) + [None]
        detail = ""
        for warm in attempts:
            out.solves += 1
            try:
                res = optimize_jump(params, window, options, warm_from=warm)
            except SolveError as e:
                detail = e.status
                continue
            if res.success:
                cleared[sill] = res
                detail = f"{res.solution.iterations} iterations, clearance {res.verification.min_clearance_m * 1000:.0f} mm"
                break
            detail = "check failed: " + "; ".join(res.verification.failures)[:80]
        ok = sill in cleared
        out.trials.append((sill, ok, detail))
        if progress:
            progress(sill, ok, detail)
        return ok

    if not trial(lo_m):
        out.time_s = time.perf_counter() - t0
        return out
    lo, hi = lo_m, hi_m
    if trial(hi):
        lo = hi
    else:
        while hi - lo > tol_m:
            mid = round(0.5 * (lo + hi), 4)
            if trial(mid):
                lo = mid
            else:
                hi = mid
    out.max_sill_m = lo
    out.best = cleared[lo]
    out.time_s = time.perf_counter() - t0
    return out
