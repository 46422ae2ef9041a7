"""``max_sill_height``: the bisection on the sill height, first against a stand-in optimizer
whose highest cleared sill is known (no IPOPT), then once with the real optimizer."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from jumpnav.errors import ParameterError, SolveError
from jumpnav.jump import search
from jumpnav.jump.search import max_sill_height


class Optimizer:
    """Stands in for ``optimize_jump``: clears every sill up to ``limit_m`` [m]; with
    ``warm_fails`` every warm-started solve fails (as a bad warm start can); records each call."""

    def __init__(self, limit_m: float, warm_fails: bool = False, error_above: bool = False):
        self.limit_m, self.warm_fails, self.error_above = limit_m, warm_fails, error_above
        self.calls: list[tuple[float, float | None, float]] = []  # (sill, warm start's sill, head)

    def __call__(self, params, window, options, warm_from=None):
        self.calls.append((window.sill_m, None if warm_from is None else warm_from.window.sill_m, window.head_m))
        ok = window.sill_m <= self.limit_m and not (self.warm_fails and warm_from is not None)
        if not ok and self.error_above:
            raise SolveError("did not converge", status="Maximum_Iterations_Exceeded")
        return SimpleNamespace(success=ok, window=window, solution=SimpleNamespace(iterations=7),
                               verification=SimpleNamespace(min_clearance_m=0.02,
                                                            failures=[] if ok else ["collision with the sill"]))


@pytest.fixture
def optimizer(monkeypatch):
    def make(limit_m, **kw):
        opt = Optimizer(limit_m, **kw)
        monkeypatch.setattr(search, "optimize_jump", opt)
        return opt
    return make


@pytest.mark.parametrize("limit_m", [0.05, 0.0512, 0.137, 0.237, 0.4999, 0.59])
def test_bisection_brackets_the_highest_cleared_sill(optimizer, limit_m):
    opt = optimizer(limit_m)
    res = max_sill_height(None, tol_m=0.01)
    assert res.max_sill_m <= limit_m < res.max_sill_m + 0.01
    assert res.best.window.sill_m == res.max_sill_m and res.best.success
    # every trial's verdict is the optimizer's, the first two are the bracket's ends
    assert [s for s, _, _ in res.trials[:2]] == [0.05, 0.60]
    assert all(ok == (s <= limit_m) for s, ok, _ in res.trials)
    # a bisection of 0.55 m to 1 cm: six halvings after the two ends
    assert len(res.trials) == 2 + math.ceil(math.log2(0.55 / 0.01))
    # a cleared trial takes one solve; a failed one two (warm, then cold) once a sill was cleared
    assert res.solves == len(opt.calls) == sum(1 if ok else 2 for _, ok, _ in res.trials)


def test_warm_start_comes_from_the_nearest_cleared_sill(optimizer):
    opt = optimizer(0.237)
    max_sill_height(None, tol_m=0.01)
    cleared = []
    for sill, warm, _ in opt.calls:
        if warm is not None:
            assert warm == min(cleared, key=lambda s: abs(s - sill))
        if sill <= 0.237 and sill not in cleared:
            cleared.append(sill)
    assert opt.calls[0][1] is None  # the first solve has nothing to start from


def test_a_failed_warm_start_is_retried_cold(optimizer):
    """A warm start that fails proves nothing: every warm-started solve fails here, and the
    cold retries still find the same sill."""
    opt = optimizer(0.237, warm_fails=True)
    res = max_sill_height(None, tol_m=0.01)
    assert res.max_sill_m <= 0.237 < res.max_sill_m + 0.01
    warm = [c for c in opt.calls if c[1] is not None]
    cold = [c for c in opt.calls if c[1] is None]
    assert len(warm) == len(res.trials) - 1 and len(cold) == len(res.trials)


def test_lowest_sill_not_cleared_is_none(optimizer):
    opt = optimizer(0.02)
    res = max_sill_height(None, lo_m=0.05)
    assert res.max_sill_m is None and res.best is None
    assert res.trials == [(0.05, False, "check failed: collision with the sill")] and len(opt.calls) == 1


def test_highest_sill_cleared_ends_the_search(optimizer):
    opt = optimizer(1.0)
    res = max_sill_height(None, lo_m=0.10, hi_m=0.30)
    assert res.max_sill_m == 0.30 and [s for s, _, _ in res.trials] == [0.10, 0.30]
    assert opt.calls[1][1] == 0.10  # warm-started from the low sill


def test_head_bar_caps_the_search_and_is_passed_on(optimizer):
    opt = optimizer(1.0)
    res = max_sill_height(None, head_m=0.40)
    assert res.max_sill_m == pytest.approx(0.39)
    assert {head for _, _, head in opt.calls} == {0.40}
    with pytest.raises(ParameterError, match="no room"):
        max_sill_height(None, head_m=0.055, lo_m=0.05)


def test_solver_errors_are_failed_trials_with_the_status(optimizer):
    optimizer(0.20, error_above=True)
    res = max_sill_height(None, lo_m=0.10, hi_m=0.30, tol_m=0.05)
    assert res.max_sill_m <= 0.20 < res.max_sill_m + 0.05
    failed = [d for _, ok, d in res.trials if not ok]
    assert failed and all(d == "Maximum_Iterations_Exceeded" for d in failed)


@pytest.mark.parametrize("kw, word", [(dict(tol_m=0.0), "tolerance"), (dict(tol_m=0.3), "tolerance"),
                                      (dict(lo_m=0.3, hi_m=0.2), "lo_m < hi_m"), (dict(lo_m=0.0), "lo_m < hi_m")])
def test_bad_bracket_or_tolerance_is_refused(optimizer, kw, word):
    opt = optimizer(0.2)
    with pytest.raises(ParameterError, match=word):
        max_sill_height(None, **kw)
    assert opt.calls == []


@pytest.mark.slow
def test_the_real_optimizer_clears_the_papers_hardware_sill(base_params):
    """Bisection in [0.15, 0.24] m without payload or head bar, 10 cm tolerance: 0.24 m is the
    paper's hardware result (and the ``high_jump`` case, solved under a 0.90 m head bar), so the
    search ends at its upper end with a plan whose key points pass over that sill."""
    res = max_sill_height(base_params, lo_m=0.15, hi_m=0.24, tol_m=0.10)
    assert [(s, ok) for s, ok, _ in res.trials] == [(0.15, True), (0.24, True)], res.trials
    assert res.max_sill_m == 0.24
    best = res.best
    assert best.window.sill_m == 0.24 and math.isinf(best.window.head_m)
    assert best.success and best.verification.passed, best.verification.failures
    pts = best.trajectory.points
    over = (pts[:, :, 0] > best.window.x_near_m) & (pts[:, :, 0] < best.window.x_far_m)
    assert over.any() and np.all(pts[:, :, 1][over] > 0.24)
