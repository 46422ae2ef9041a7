"""Suite-wide settings and the split into the fast inner-loop suite and the whole suite.

``make test`` runs everything. ``make test-fast`` runs the tests not marked ``slow`` with
JUMPNAV_TEST_FAST=1, under which an IPOPT solve or a closed-loop navigation run fails the test
that starts it: a test that needs one must be marked slow (by hand, or through one of the
fixtures or modules listed here), so the fast suite cannot grow slow unnoticed.
"""

import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

SLOW_FIXTURES = frozenset({"paper_jump", "high_jump", "low_head_jump", "open_head_jump", "transfer_jump",
                           "paper_case", "plan"})
"""Fixtures that solve a jump with IPOPT."""
SLOW_MODULES = frozenset({"test_optimize.py", "test_closed_loop.py", "test_closed_loop_jump.py",
                          "test_navigate_cli.py", "test_jump_paper_case.py", "test_jump_urdf_model.py"})
"""Test files whose every test solves a jump or runs the closed loop."""


def pytest_collection_modifyitems(config, items):
    for item in items:
        if SLOW_FIXTURES & set(getattr(item, "fixturenames", ())) or item.path.name in SLOW_MODULES:
            item.add_marker(pytest.mark.slow)


def _refuse(what):
    def refuse(*args, **kwargs):
        raise AssertionError(f"{what} in the fast suite: mark this test slow (tests/conftest.py)")
    return refuse


@pytest.fixture(scope="session", autouse=True)
def _fast_suite_runs_no_solver():
    if os.environ.get("JUMPNAV_TEST_FAST") != "1":
        yield
        return
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("jumpnav.jump.solve.solve_nlp", _refuse("an IPOPT solve"))
        mp.setattr("jumpnav.jump.optimize.solve_nlp", _refuse("an IPOPT solve"))
        mp.setattr("jumpnav.behavior.navigator.Navigator.run", _refuse("a closed-loop navigation run"))
        yield
