"""Checks shared by the settings dataclasses (called from their ``__post_init__``)."""

from __future__ import annotations

import math
from dataclasses import fields

from jumpnav.errors import ParameterError


def require_nonnegative(obj, names=None) -> None:
    """Raise ParameterError unless every named field of ``obj`` (default: all its dataclass
    fields) is a finite number >= 0; the message names the class and the field."""
    for name in names if names is not None else (f.name for f in fields(obj)):
        v = getattr(obj, name)
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0
        if not ok:
            raise ParameterError(f"{type(obj).__name__}.{name} must be finite and >= 0, got {v!r}")


def require_positive(obj, names) -> None:
    """Raise ParameterError unless every named field of ``obj`` is a finite number > 0.

    The message names the class and the field: ``"LocalPlannerConfig.v_max must be finite and
    > 0, got -1.0"``.
    """
    for name in names:
        v = getattr(obj, name)
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0
        if not ok:
            raise ParameterError(f"{type(obj).__name__}.{name} must be finite and > 0, got {v!r}")
