"""The CLI's model commands and error handling (run in-process)."""

import json

import mujoco
import pytest

from jumpnav.cli.main import main


def test_model_info_json(capsys):
    assert main(["model", "info", "--json", "--payload", "2.25"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["total_mass_kg"] == pytest.approx(8.912 + 2.25, abs=1e-6)
    assert out["joints"]["knee"]["torque_max_nm"] == pytest.approx(27.99)
    assert out["standing_height_m"] > 0.25


def test_model_export_loads(tmp_path, capsys):
    path = tmp_path / "sub" / "robot.xml"
    assert main(["model", "export", "--payload", "1.0", "-o", str(path)]) == 0
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.nu == 12 and model.key("home").id == 0


@pytest.mark.parametrize("argv", [
    ["model", "info", "--payload", "-2"],
    ["model", "info", "--payload", "nan"],
    ["model", "info", "--colour", "red"],
    ["model", "frobnicate"],
])
def test_bad_arguments_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2


def test_payload_too_heavy_exit_2(tmp_path, capsys):
    path = tmp_path / "x.xml"
    assert main(["model", "export", "--payload", "900", "-o", str(path)]) == 2
    assert "more than the robot can stand with" in capsys.readouterr().err
    assert not path.exists()


def test_bad_params_file_exit_2(tmp_path, capsys):
    bad = tmp_path / "r.toml"
    bad.write_text("[body]\nmass_kg = 1\n")
    assert main(["--params", str(bad), "model", "info"]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "missing" in err
