"""The public API: what `import jumpnav` offers, and that it works end to end."""

import numpy as np
import pytest

import jumpnav


def test_public_names_are_documented():
    for name in jumpnav.__all__:
        obj = getattr(jumpnav, name)
        if callable(obj):
            assert obj.__doc__, f"jumpnav.{name} has no docstring"


def test_models_from_one_params_object():
    params = jumpnav.load_params().with_payload(2.25)
    planar = jumpnav.PlanarModel(params)
    model = jumpnav.build_scene_model(params)
    assert np.sum(model.body_mass) == pytest.approx(planar.total_mass_kg)
    assert issubclass(jumpnav.ParameterError, jumpnav.JumpnavError)
    with pytest.raises(jumpnav.ParameterError):
        params.with_payload(-1)
