"""``jumpnav world show|export``: files written on success, exit code 2 and no file on bad input."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from jumpnav.cli.main import main
from jumpnav.world import load_world

WORLDS = Path(__file__).resolve().parents[2] / "worlds"


def test_show_writes_a_png(tmp_path):
    out = tmp_path / "top.png"
    assert main(["world", "show", str(WORLDS / "paper-room.yaml"), "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_export_writes_a_loadable_scene(tmp_path):
    out = tmp_path / "scene.xml"
    assert main(["world", "export", str(WORLDS / "paper-room.yaml"), "-o", str(out)]) == 0
    m = mujoco.MjModel.from_xml_path(str(out))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    # every solid of the world file is a geom of its name, where the world file puts it
    world = load_world(WORLDS / "paper-room.yaml")
    solids = world.solids()
    assert {s.name for s in solids} >= {"box_0", "window_0_lower_bar", "window_0_upper_bar"}
    for s in solids:
        np.testing.assert_allclose(d.geom(s.name).xpos, s.center_m, atol=1e-9, err_msg=s.name)
        np.testing.assert_allclose(m.geom(s.name).size, s.half_size_m, atol=1e-9, err_msg=s.name)


def test_bad_world_exits_2_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text((WORLDS / "window-ahead.yaml").read_text().replace("head: 0.60", "head: 0.10"))
    out = tmp_path / "scene.xml"
    assert main(["world", "export", str(bad), "-o", str(out)]) == 2
    assert "head (0.1) must be above sill (0.13)" in capsys.readouterr().err
    assert not out.exists()
    assert main(["world", "show", str(bad), "-o", str(tmp_path / "top.png")]) == 2
    assert not (tmp_path / "top.png").exists()
