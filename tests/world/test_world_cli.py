"""``jumpnav world show|export``: files written on success, exit code 2 and no file on bad input."""

from __future__ import annotations

from pathlib import Path

import mujoco

from jumpnav.cli.main import main

WORLDS = Path(__file__).resolve().parents[2] / "worlds"


def test_show_writes_a_png(tmp_path):
    out = tmp_path / "top.png"
    assert main(["world", "show", str(WORLDS / "paper-room.yaml"), "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_export_writes_a_loadable_scene(tmp_path):
    out = tmp_path / "scene.xml"
    assert main(["world", "export", str(WORLDS / "paper-room.yaml"), "-o", str(out)]) == 0
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.geom("window_0_upper_bar").id >= 0 and m.geom("box_0").id >= 0


def test_bad_world_exits_2_and_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text((WORLDS / "window-ahead.yaml").read_text().replace("head: 0.60", "head: 0.10"))
    out = tmp_path / "scene.xml"
    assert main(["world", "export", str(bad), "-o", str(out)]) == 2
    assert "head (0.1) must be above sill (0.13)" in capsys.readouterr().err
    assert not out.exists()
    assert main(["world", "show", str(bad), "-o", str(tmp_path / "top.png")]) == 2
    assert not (tmp_path / "top.png").exists()
