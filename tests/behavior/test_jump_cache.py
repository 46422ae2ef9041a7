"""The jump cache folder (``jumpnav.cli.navigate.jump_cache_dir``): one folder per robot
(parameters, payload) and jump code, the same folder for the same robot and code wherever the
project is checked out."""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import jumpnav
from jumpnav.cli.navigate import jump_cache_dir
from jumpnav.robot.params import default_params_path, load_params

ROOT = Path("cache-root")
PRINT_KEY = ("import sys; from pathlib import Path; import jumpnav; from jumpnav.robot.params import load_params; "
             "from jumpnav.cli.navigate import jump_cache_dir; p = load_params(); "
             "print(jumpnav.__file__); print(p.source); print(jump_cache_dir(p, Path(sys.argv[1])))")


@pytest.fixture(scope="module")
def params():
    return load_params()


def test_same_robot_same_folder_under_the_root_given(params):
    key = jump_cache_dir(params, ROOT)
    assert key.parent == ROOT and len(key.name) == 12
    assert jump_cache_dir(load_params(), ROOT) == key
    assert jump_cache_dir(params.with_payload(2.25), ROOT) == jump_cache_dir(params.with_payload(2.25), ROOT)
    # a zero payload of the file's size and offset is the file's robot
    assert jump_cache_dir(params.with_payload(0.0), ROOT) == key


def test_payload_and_every_kind_of_parameter_change_the_folder(params):
    key = jump_cache_dir(params, ROOT)
    keys = {
        "payload 2.25": jump_cache_dir(params.with_payload(2.25), ROOT),
        "payload 1.0": jump_cache_dir(params.with_payload(1.0), ROOT),
        "payload offset": jump_cache_dir(params.with_payload(2.25, offset_m=(0.02, 0.0)), ROOT),
        "trunk mass": jump_cache_dir(dataclasses.replace(params, body=dataclasses.replace(params.body, mass_kg=3.4)),
                                     ROOT),
        "knee length": jump_cache_dir(dataclasses.replace(params, leg=dataclasses.replace(
            params.leg, knee=dataclasses.replace(params.leg.knee, length_m=0.2))), ROOT),
        "stance": jump_cache_dir(dataclasses.replace(params, stance=dataclasses.replace(params.stance, hip_rad=-0.7)),
                                 ROOT),
    }
    assert key not in keys.values()
    assert len(set(keys.values())) == len(keys), keys


def test_the_parameter_file_path_is_not_part_of_the_folder(params, tmp_path):
    """RobotParams.source names the file read; the same file elsewhere is the same robot."""
    copy = tmp_path / "elsewhere" / "mini_cheetah.toml"
    copy.parent.mkdir()
    shutil.copy(default_params_path(), copy)
    moved = load_params(copy)
    assert moved.source != params.source and moved == params
    assert jump_cache_dir(moved, ROOT) == jump_cache_dir(params, ROOT)
    edited = tmp_path / "edited.toml"
    edited.write_text(default_params_path().read_text().replace("mass_kg = 3.3\n", "mass_kg = 3.4\n", 1))
    assert jump_cache_dir(load_params(edited), ROOT) != jump_cache_dir(params, ROOT)


def _checkout(tmp_path: Path, name: str) -> Path:
    """A copy of the jumpnav package in another folder (as another checkout would have it)."""
    src = Path(jumpnav.__file__).parent
    dst = tmp_path / name / "jumpnav"
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
    return dst


def _key_in(pkg: Path) -> str:
    """The cache folder name computed by the package copy ``pkg`` (in its own interpreter)."""
    out = subprocess.run([sys.executable, "-c", PRINT_KEY, str(ROOT)], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": str(pkg.parent)}, cwd=pkg.parent).stdout
    module, source, key = out.splitlines()
    assert Path(module).resolve() == (pkg / "__init__.py").resolve()  # the copy ran, not the installed package
    assert Path(source).resolve().is_relative_to(pkg.resolve())  # ... with the copy's parameter file
    return Path(key).name


def test_the_same_code_in_another_folder_reuses_the_cache(params, tmp_path):
    here = jump_cache_dir(params, ROOT).name
    assert _key_in(_checkout(tmp_path, "other-checkout")) == here
    # a change outside the jump code (mapping) keeps the jumps
    pkg = _checkout(tmp_path, "mapping-changed")
    (pkg / "mapping" / "grid.py").write_text((pkg / "mapping" / "grid.py").read_text() + "\n# edited\n")
    assert _key_in(pkg) == here


@pytest.mark.parametrize("path", ["jump/solve.py", "control/jump_controller.py", "robot/data/mini_cheetah.toml"])
def test_a_change_of_the_jump_code_gives_another_folder(params, tmp_path, path):
    pkg = _checkout(tmp_path, "jump-code-changed")
    (pkg / path).write_text((pkg / path).read_text() + "\n# edited\n")
    assert _key_in(pkg) != jump_cache_dir(params, ROOT).name
