"""Every bad input is refused cleanly: exit code 2, one message naming the file and the key or
flag, no traceback, and no output file left behind; the Python API raises the project's own
error types (:mod:`jumpnav.errors`) for the same inputs."""

from __future__ import annotations

import dataclasses
import inspect
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from jumpnav.cli.main import main
from jumpnav.errors import JumpnavError, ParameterError, SolveError
from jumpnav.robot.params import load_params
from jumpnav.world import load_world, world_from_dict, world_params
from jumpnav.world.model import MAP_CELL_M, MAX_MAP_CELLS, World
from jumpnav.world.yaml_file import MAX_YAML_BYTES, parse_yaml, read_yaml_file

WORLDS = Path(__file__).resolve().parents[1] / "worlds"
BINARY = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe\xfa"

BASE = """name: t
bounds: [0, 0, 10, 6]
start: [1, 3, 0]
goal: [4, 3]
"""

ALIAS_BOMB = """bounds: [&a [l,l,l,l,l,l,l,l,l], &b [*a,*a,*a,*a,*a,*a,*a,*a,*a], &c [*b,*b,*b,*b,*b,*b,*b,*b,*b],
  &d [*c,*c,*c,*c,*c,*c,*c,*c,*c], &e [*d,*d,*d,*d,*d,*d,*d,*d,*d], &f [*e,*e,*e,*e,*e,*e,*e,*e,*e], *f]
start: [1, 3, 0]
goal: [4, 3]
"""


def _run(argv, capsys) -> tuple[int, str]:
    """The CLI in-process: (exit code, stderr). An uncaught exception fails the test."""
    try:
        rc = main(argv)
    except SystemExit as e:  # argparse errors
        rc = e.code
    return rc, capsys.readouterr().err


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


# ---- files that are not text, or not files ------------------------------------------------
@pytest.mark.parametrize("command", [["world", "show"], ["world", "export"]])
def test_binary_world_file_exit_2_names_the_file(tmp_path, capsys, command):
    bad = tmp_path / "w.yaml"
    bad.write_bytes(BINARY)
    out = tmp_path / "out.file"
    rc, err = _run([*command, str(bad), "-o", str(out)], capsys)
    assert rc == 2
    assert f"{bad}: world file is not UTF-8 text" in err and err.count("\n") == 1
    assert _files(tmp_path) == {"w.yaml"}


def test_binary_world_file_in_a_subprocess_prints_no_traceback(tmp_path):
    bad = tmp_path / "w.yaml"
    bad.write_bytes(BINARY)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    p = subprocess.run([sys.executable, "-m", "jumpnav", "navigate", str(bad), "--out", str(tmp_path / "run")],
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr and str(bad) in p.stderr
    assert p.stderr.startswith("jumpnav: error: ")
    assert not (tmp_path / "run").exists()


def test_directory_as_world_file(tmp_path, capsys):
    rc, err = _run(["world", "show", str(tmp_path), "-o", str(tmp_path / "top.png")], capsys)
    assert rc == 2 and f"cannot read world file {tmp_path}: it is a directory" in err
    assert _files(tmp_path) == set()
    with pytest.raises(ParameterError, match="is a directory"):
        load_world(tmp_path)


@pytest.mark.parametrize("kind", ["binary", "directory"])
def test_bad_params_file(tmp_path, capsys, kind):
    if kind == "binary":
        bad = tmp_path / "r.toml"
        bad.write_bytes(BINARY)
        needle = f"{bad}: parameter file is not UTF-8 text"
    else:
        bad = tmp_path / "dir.toml"
        bad.mkdir()
        needle = f"{bad}: parameter file is a directory"
    out = tmp_path / "x.xml"
    rc, err = _run(["--params", str(bad), "model", "export", "-o", str(out)], capsys)
    assert rc == 2 and needle in err
    assert not out.exists()
    with pytest.raises(ParameterError, match=needle.split(": ", 1)[1]):
        load_params(bad)


def test_params_file_too_large(tmp_path):
    from jumpnav.robot.params import MAX_PARAMS_BYTES

    big = tmp_path / "big.toml"
    big.write_text("#" * (MAX_PARAMS_BYTES + 1))
    with pytest.raises(ParameterError, match="larger than"):
        load_params(big)


# ---- world bounds -------------------------------------------------------------------------
@pytest.mark.parametrize("xmax", ["1e9", "20000", "2e4"])
def test_huge_bounds_refused_naming_the_key(tmp_path, capsys, xmax):
    w = _write(tmp_path, "big.yaml", BASE.replace("[0, 0, 10, 6]", f"[0, 0, {xmax}, 6]"))
    out = tmp_path / "scene.xml"
    rc, err = _run(["world", "export", str(w), "-o", str(out)], capsys)
    assert rc == 2 and f"{w}: bounds" in err and f"at most {MAX_MAP_CELLS} cells" in err
    assert not out.exists()


def test_map_cap_boundary():
    side = math.sqrt(MAX_MAP_CELLS) * MAP_CELL_M  # the largest square allowed
    World(bounds_m=(0.0, 0.0, side, side), start=(1.0, 1.0, 0.0), goal_m=(2.0, 2.0))
    with pytest.raises(ParameterError, match="map cells"):
        World(bounds_m=(0.0, 0.0, side + MAP_CELL_M, side), start=(1.0, 1.0, 0.0), goal_m=(2.0, 2.0))


def test_map_cell_is_the_navigation_maps_resolution():
    from jumpnav.mapping.voxel_grid import VoxelGridParams
    from jumpnav.planning.global_planner import GlobalPlannerConfig

    assert MAP_CELL_M == VoxelGridParams().resolution_m == GlobalPlannerConfig().resolution_m


# ---- structure of the world file ----------------------------------------------------------
@pytest.mark.parametrize("value", ["0", "{}", "''", "false", "box", "{box: {center: [3, 1]}}"])
def test_obstacles_must_be_a_list(tmp_path, value):
    w = _write(tmp_path, "o.yaml", BASE + f"obstacles: {value}\n")
    with pytest.raises(ParameterError, match=rf"{w.name}: obstacles must be a list"):
        load_world(w)


@pytest.mark.parametrize("value", ["[]", ""])
def test_empty_obstacles_accepted(tmp_path, value):
    w = _write(tmp_path, "o.yaml", BASE + f"obstacles: {value}\n")
    assert load_world(w).obstacles == ()


@pytest.mark.parametrize("text,key,line", [
    (BASE + "goal: [5, 3]\n", "'goal'", 5),
    (BASE + "obstacles:\n  - box: {center: [3, 1], size: [1, 1, 1], center: [4, 1]}\n", "'center'", 6),
    (BASE.replace("name: t\n", "name: t\nname: u\n"), "'name'", 2),
])
def test_duplicate_keys_refused(tmp_path, capsys, text, key, line):
    w = _write(tmp_path, "dup.yaml", text)
    rc, err = _run(["world", "show", str(w), "-o", str(tmp_path / "top.png")], capsys)
    assert rc == 2 and f"{w}: duplicate key {key} at line {line}" in err
    assert not (tmp_path / "top.png").exists()


def test_alias_bomb_refused_with_a_short_message(tmp_path, capsys):
    w = _write(tmp_path, "bomb.yaml", ALIAS_BOMB)
    rc, err = _run(["world", "show", str(w), "-o", str(tmp_path / "top.png")], capsys)
    assert rc == 2
    assert f"{w}: YAML anchor &a at line 1: anchors and aliases are not allowed" in err
    assert len(err) < 300
    assert not (tmp_path / "top.png").exists()


def test_any_alias_refused():
    with pytest.raises(ParameterError, match="f.yaml: YAML anchor &x at line 1"):
        parse_yaml("a: &x 1\nb: *x\n", "f.yaml")
    with pytest.raises(ParameterError, match="merge key"):
        parse_yaml("<<: {a: 1}\nb: 2\n", "f.yaml")


def test_long_values_give_short_messages(tmp_path):
    w = _write(tmp_path, "long.yaml", BASE.replace("goal: [4, 3]", "goal: [" + ", ".join(["1"] * 100_000) + "]"))
    with pytest.raises(ParameterError, match="goal must be a list of 2 numbers") as e:
        load_world(w)
    assert len(str(e.value)) < 300


def test_yaml_file_too_large(tmp_path):
    w = _write(tmp_path, "huge.yaml", BASE + "#" * MAX_YAML_BYTES)
    with pytest.raises(ParameterError, match=f"huge.yaml: world file larger than {MAX_YAML_BYTES} bytes"):
        load_world(w)


def test_invalid_yaml_gives_one_line_with_the_position(tmp_path):
    w = _write(tmp_path, "broken.yaml", "bounds: [0, 0, 1\n")
    with pytest.raises(ParameterError) as e:
        load_world(w)
    msg = str(e.value)
    assert msg.startswith(f"{w}: not valid YAML at line 2") and "\n" not in msg


# ---- numbers ------------------------------------------------------------------------------
@pytest.mark.parametrize("text,value", [("1e-1", 0.1), ("2E3", 2000.0), ("-2e-2", -0.02), ("+1e1", 10.0),
                                        ("1.0e3", 1000.0), ("1.5", 1.5), (".5", 0.5), ("10", 10),
                                        ("'1e-1'", "1e-1"), ("e1", "e1"), ("1e", "1e"), ("1e-1x", "1e-1x")])
def test_exponent_numbers_read_as_floats(text, value):
    got = parse_yaml(f"a: {text}\n", "f.yaml")["a"]
    assert got == value and type(got) is type(value)


def test_exponent_size_accepted_in_a_world(tmp_path):
    w = _write(tmp_path, "sci.yaml", BASE.replace("[0, 0, 10, 6]", "[0, 0, 1e1, 6]")
               + "obstacles:\n  - box: {center: [3, 1], size: [1e-1, 5E-1, 2.5e-1]}\n")
    world = load_world(w)
    assert world.bounds_m == (0.0, 0.0, 10.0, 6.0)
    assert world.obstacles[0].size_m == (0.1, 0.5, 0.25)


# ---- payload ------------------------------------------------------------------------------
def test_world_payload_too_heavy_names_file_and_key(tmp_path, capsys):
    w = _write(tmp_path, "heavy.yaml", BASE + "payload_kg: 1000\n")
    out = tmp_path / "scene.xml"
    rc, err = _run(["world", "export", str(w), "-o", str(out)], capsys)
    assert rc == 2 and f"{w}: payload_kg: payload 1000 kg is more than the robot can stand with" in err
    assert not out.exists()
    with pytest.raises(ParameterError, match=r"heavy.yaml: payload_kg: payload 1000 kg"):
        world_params(load_world(w), load_params())


def test_world_payload_within_limits_is_applied(tmp_path):
    w = _write(tmp_path, "ok.yaml", BASE + "payload_kg: 2.25\n")
    assert world_params(load_world(w), load_params()).payload.mass_kg == 2.25


# ---- output paths -------------------------------------------------------------------------
def _no_simulation(monkeypatch):
    import jumpnav.runs.walk_sim as walk_sim

    def refuse(*a, **k):
        raise AssertionError("the simulation started although the input is bad")

    monkeypatch.setattr(walk_sim, "simulate_walk", refuse)


@pytest.mark.parametrize("flag,name", [("--plot", "x.png"), ("--video", "v.gif")])
def test_walk_output_in_a_missing_folder_refused_before_simulating(tmp_path, capsys, monkeypatch, flag, name):
    _no_simulation(monkeypatch)
    target = tmp_path / "missing" / "dir" / name
    rc, err = _run(["walk", "--duration", "1", flag, str(target)], capsys)
    assert rc == 2 and f"{flag} {target}: directory {target.parent} does not exist" in err
    assert _files(tmp_path) == set()


def test_walk_plot_that_is_a_directory_refused(tmp_path, capsys, monkeypatch):
    _no_simulation(monkeypatch)
    d = tmp_path / "v.png"
    d.mkdir()
    rc, err = _run(["walk", "--duration", "1", "--plot", str(d)], capsys)
    assert rc == 2 and f"--plot {d} is a directory" in err


def test_walk_writes_nothing_unless_asked(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, _ = _run(["walk", "--duration", "0.3"], capsys)
    assert rc == 0
    assert _files(tmp_path) == set()


def test_world_show_into_a_missing_folder_refused(tmp_path, capsys):
    target = tmp_path / "nope" / "top.png"
    rc, err = _run(["world", "show", str(WORLDS / "paper-room.yaml"), "-o", str(target)], capsys)
    assert rc == 2 and f"-o/--out {target}: directory {target.parent} does not exist" in err
    assert _files(tmp_path) == set()


# ---- windows out of the robot's reach -----------------------------------------------------
def test_window_out_of_reach_refused_before_ipopt(tmp_path, capsys, monkeypatch):
    import jumpnav.jump.optimize as optimize

    def refuse(*a, **k):
        raise AssertionError("the optimizer started although the window is out of reach")

    monkeypatch.setattr(optimize, "optimize_jump", refuse)
    out = tmp_path / "jump"
    rc, err = _run(["jump", "optimize", "--sill", "2.8", "--head", "2.95", "--out", str(out)], capsys)
    assert rc == 2 and "--sill 2.8 m is out of the robot's reach" in err
    assert _files(tmp_path) == set()


def test_optimize_jump_refuses_out_of_reach_without_building_the_problem(monkeypatch):
    import jumpnav.jump.optimize as optimize
    from jumpnav.jump.window import Window

    def refuse(*a, **k):
        raise AssertionError("the NLP was built although the window is out of reach")

    monkeypatch.setattr(optimize, "get_problem", refuse)
    with pytest.raises(SolveError) as e:
        optimize.optimize_jump(load_params(), Window(sill_m=2.8, head_m=2.95))
    assert e.value.status == "Out_Of_Reach" and "sill_m 2.8 m is out of the robot's reach" in str(e.value)


def test_reach_from_the_robot_geometry():
    from jumpnav.jump.search import max_sill_height
    from jumpnav.jump.window import REACH_LEG_LENGTHS, Window, check_reach, sill_reach_m

    params = load_params()
    reach = sill_reach_m(params)
    assert reach == pytest.approx(params.standing_height_m() + REACH_LEG_LENGTHS * params.leg_length_m)
    # the bisection's default upper sill must stay within reach, or max-height would be refused
    hi_default = inspect.signature(max_sill_height).parameters["hi_m"].default
    assert hi_default == 0.60 and hi_default < reach
    check_reach(params, Window(sill_m=reach, head_m=math.inf))  # the boundary is within reach
    with pytest.raises(ParameterError, match="--sill"):
        check_reach(params, Window(sill_m=reach + 1e-6, head_m=math.inf), "--sill")
    longer = dataclasses.replace(params, leg=dataclasses.replace(
        params.leg, knee=dataclasses.replace(params.leg.knee, length_m=2 * params.leg.knee.length_m)))
    assert sill_reach_m(longer) > reach + params.leg.knee.length_m


# ---- the API's error types ----------------------------------------------------------------
@pytest.mark.parametrize("text", [BASE + "obstacles: 0\n", BASE + "goal: [5, 3]\n", ALIAS_BOMB,
                                  BASE.replace("[0, 0, 10, 6]", "[0, 0, 1e9, 6]")])
def test_api_raises_project_errors(tmp_path, text):
    w = _write(tmp_path, "w.yaml", text)
    with pytest.raises(ParameterError) as e:
        load_world(w)
    assert isinstance(e.value, JumpnavError) and str(w) in str(e.value)


def test_world_from_dict_refuses_the_same_structure():
    raw = parse_yaml(BASE + "obstacles: {}\n", "d.yaml")
    with pytest.raises(ParameterError, match="d.yaml: obstacles must be a list"):
        world_from_dict(raw, "d.yaml")


def test_read_yaml_file_refuses_a_missing_file(tmp_path):
    with pytest.raises(ParameterError, match="cannot read map file"):
        read_yaml_file(tmp_path / "missing.yaml", "map file")


def test_dump_yaml_writes_no_aliases_and_reads_back(tmp_path):
    from jumpnav.world.yaml_file import dump_yaml

    shared = [1.0, 2.0]
    text = dump_yaml({"a": shared, "b": shared})
    assert "&" not in text and "*" not in text
    assert parse_yaml(text, "d.yaml") == {"a": [1.0, 2.0], "b": [1.0, 2.0]}


def test_an_unwritable_output_is_exit_2_without_traceback(tmp_path, capsys, monkeypatch):
    from jumpnav.cli import main as cli_main
    from jumpnav.cli import model as cli_model

    def write_fails(args):
        raise PermissionError(13, "Permission denied", str(tmp_path / "out.png"))
    monkeypatch.setattr(cli_model, "_info", write_fails)
    assert cli_main.main(["model", "info"]) == 2
    err = capsys.readouterr().err
    assert "out.png: Permission denied" in err and "Traceback" not in err


def test_an_internal_error_is_one_line_exit_3(capsys, monkeypatch):
    from jumpnav.cli import main as cli_main
    from jumpnav.cli import model as cli_model

    def bug(args):
        raise ZeroDivisionError("division by zero")
    monkeypatch.setattr(cli_model, "_info", bug)
    monkeypatch.delenv("JUMPNAV_DEBUG", raising=False)
    assert cli_main.main(["model", "info"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: ZeroDivisionError" in err and "Traceback" not in err
