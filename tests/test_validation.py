"""The shared settings check: it names the class and field, and rejects every non-positive kind."""

import math
from dataclasses import dataclass

import pytest

from jumpnav.errors import ParameterError
from jumpnav.planning.local_planner import LocalPlannerConfig
from jumpnav.validation import require_positive


@dataclass
class Box:
    a: object = 1.0
    b: object = 2


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, True, "3"])
def test_rejects_and_names_the_field(bad):
    with pytest.raises(ParameterError, match=r"Box\.b must be finite and > 0"):
        require_positive(Box(b=bad), ("a", "b"))


def test_accepts_positive_numbers_and_is_used_by_configs():
    require_positive(Box(), ("a", "b"))
    with pytest.raises(ParameterError, match=r"LocalPlannerConfig\.\w+ must be finite and > 0"):
        LocalPlannerConfig(**{next(k for k in LocalPlannerConfig().__dict__ if k != "nodes"): -1.0})
