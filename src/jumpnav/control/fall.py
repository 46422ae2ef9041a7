"""Fall detection: the trunk too low or tilted more than a limit (default 60 degrees)."""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np

from jumpnav.errors import ParameterError


@dataclass(frozen=True)
class FallCriteria:
    """A fall: trunk origin below ``min_height_m`` [m] or body z axis tilted over ``max_tilt_deg``."""

    min_height_m: float = 0.12
    max_tilt_deg: float = 60.0

    def __post_init__(self):
        if not (np.isfinite(self.min_height_m) and self.min_height_m > 0):
            raise ParameterError(f"FallCriteria.min_height_m must be > 0 m, got {self.min_height_m!r}")
        if not (0 < self.max_tilt_deg < 180):
            raise ParameterError(f"FallCriteria.max_tilt_deg must be in (0, 180), got {self.max_tilt_deg!r}")


def tilt_deg(body_rotation: np.ndarray) -> float:
    """Angle between the body z axis and the world z axis [deg]."""
    return math.degrees(math.acos(max(-1.0, min(1.0, float(body_rotation[2, 2])))))


def fall_reason(height_m: float, body_rotation: np.ndarray, criteria: FallCriteria = FallCriteria()) -> str | None:
    """None when upright, else a message saying which criterion was crossed."""
    t = tilt_deg(body_rotation)
    if t > criteria.max_tilt_deg:
        return f"tilted {t:.0f} deg (limit {criteria.max_tilt_deg:g})"
    if height_m < criteria.min_height_m:
        return f"trunk at {height_m:.3f} m (limit {criteria.min_height_m:g} m)"
    return None
