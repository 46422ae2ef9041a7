"""Shared solved jumps for the jump tests (each solved once per session: IPOPT takes seconds).

Most fixtures solve the paper's formulation (preset "paper", the fastest to solve) to test the
optimizer's machinery; ``transfer_jump`` (the paper's case) and ``high_jump`` (0.24 m) solve with
the default options."""

from __future__ import annotations

import pytest

from jumpnav.jump.optimize import optimize_jump
from jumpnav.jump.options import paper_options
from jumpnav.jump.window import Window
from jumpnav.robot.params import load_params


@pytest.fixture(scope="session")
def base_params():
    return load_params()


@pytest.fixture(scope="session")
def paper_params(base_params):
    return base_params.with_payload(2.25)


@pytest.fixture(scope="session")
def paper_jump(paper_params):
    """The paper's case: 0.13 m sill, 0.60 m head, 2.25 kg payload."""
    return optimize_jump(paper_params, Window(0.13, 0.60), paper_options())


@pytest.fixture(scope="session")
def high_jump(base_params):
    """The paper's hardware result without payload: a 0.24 m sill, with the default options."""
    return optimize_jump(base_params, Window(0.24, 0.90))


@pytest.fixture(scope="session")
def low_head_jump(base_params):
    """A 0.48 m head bar over a 0.13 m sill, no payload."""
    return optimize_jump(base_params, Window(0.13, 0.48), paper_options())


@pytest.fixture(scope="session")
def open_head_jump(base_params):
    """The same sill with the head bar far away, for comparing flights."""
    return optimize_jump(base_params, Window(0.13, 0.80), paper_options())


@pytest.fixture(scope="session")
def transfer_jump(paper_params):
    """The paper's case with the default options (preset "robust", geometry "parts")."""
    return optimize_jump(paper_params, Window(0.13, 0.60))
