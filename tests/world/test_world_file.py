"""World files: the exact format, its errors (naming the key), defaults and a round trip."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from jumpnav.errors import ParameterError
from jumpnav.world import Box, Window, load_world, save_world, world_from_dict

WORLDS = Path(__file__).resolve().parents[2] / "worlds"

ISSUE_EXAMPLE = """
name: paper-room
bounds: [0.0, 0.0, 10.0, 6.0]
start: [1.0, 3.0, 0.0]
goal: [9.0, 3.0]
payload_kg: 2.25
obstacles:
  - box:
      center: [4.0, 1.5]
      size: [0.4, 3.0, 0.6]
      yaw: 0.0
  - window:
      center: [6.0, 3.0]
      yaw: 0.0
      width: 0.70
      sill: 0.13
      head: 0.60
      depth: 0.05
      height: 1.00
      post: 0.05
"""


def raw():
    return yaml.safe_load(ISSUE_EXAMPLE)


def test_issue_example_parses_to_the_numbers_written():
    w = world_from_dict(raw(), "issue.yaml")
    assert w.name == "paper-room" and w.payload_kg == 2.25
    assert w.bounds_m == (0.0, 0.0, 10.0, 6.0) and w.start == (1.0, 3.0, 0.0) and w.goal_m == (9.0, 3.0)
    box, win = w.obstacles
    assert isinstance(box, Box) and box.size_m == (0.4, 3.0, 0.6) and box.center_m == (4.0, 1.5)
    assert isinstance(win, Window)
    assert (win.width_m, win.sill_m, win.head_m, win.depth_m, win.height_m, win.post_m) == (0.7, 0.13, 0.6, 0.05, 1.0, 0.05)
    assert box.name == "box_0" and win.name == "window_0"


def test_optional_keys_take_their_defaults():
    r = raw()
    del r["name"], r["payload_kg"]
    del r["obstacles"][1]["window"]["height"], r["obstacles"][1]["window"]["post"]
    del r["obstacles"][0]["box"]["yaw"]
    w = world_from_dict(r, "room.yaml")
    assert w.name == "room" and w.payload_kg == 0.0
    assert w.obstacles[0].yaw_rad == 0.0
    assert w.obstacles[1].height_m == pytest.approx(0.70) and w.obstacles[1].post_m == 0.05
    r2 = raw()
    del r2["obstacles"]
    assert world_from_dict(r2).obstacles == ()


def _mutate(path, value):
    r = raw()
    node = r
    for k in path[:-1]:
        node = node[k]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return r


@pytest.mark.parametrize("path,value,needle", [
    (("bounds",), KeyError, "missing key bounds"),
    (("start",), KeyError, "missing key start"),
    (("goal",), KeyError, "missing key goal"),
    (("colour",), "red", "unknown key colour"),
    (("obstacles", 0, "box", "colour"), "red", "unknown key obstacles[0].box.colour"),
    (("obstacles", 1, "window", "sill"), KeyError, "missing key obstacles[1].window.sill"),
    (("obstacles", 0, "box", "size"), [0.4, -3.0, 0.6], "obstacles[0].box.size: width must be > 0"),
    (("obstacles", 0, "box", "size"), [0.4, 3.0], "obstacles[0].box.size must be a list of 3"),
    (("obstacles", 1, "window", "width"), -0.7, "obstacles[1].window.width must be > 0"),
    (("obstacles", 1, "window", "depth"), 0.0, "obstacles[1].window.depth must be > 0"),
    (("obstacles", 1, "window", "head"), 0.13, "obstacles[1].window.head (0.13) must be above sill (0.13)"),
    (("obstacles", 1, "window", "head"), 0.05, "must be above sill"),
    (("obstacles", 1, "window", "sill"), -0.1, "obstacles[1].window.sill must be >= 0"),
    (("obstacles", 1, "window", "height"), 0.5, "obstacles[1].window.height (0.5) must be above head"),
    (("start",), [11.0, 3.0, 0.0], "start [11, 3] is outside the bounds"),
    (("goal",), [9.0, -0.5], "goal [9, -0.5] is outside the bounds"),
    (("bounds",), [0.0, 0.0, -1.0, 6.0], "bounds must be"),
    (("payload_kg",), -1.0, "payload_kg must be >= 0"),
    (("goal",), [9.0, "x"], "goal[1] must be a number"),
    (("goal",), [9.0, float("nan")], "goal[1] must be finite"),
    (("obstacles", 0), {"cylinder": {}}, "unknown obstacle type 'cylinder'"),
])
def test_bad_files_name_the_key_and_the_file(path, value, needle):
    with pytest.raises(ParameterError) as e:
        world_from_dict(_mutate(path, value), "bad.yaml")
    assert needle in str(e.value) and "bad.yaml" in str(e.value)


def test_load_world_errors_name_the_file(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("bounds: [0, 0, 1\n")
    with pytest.raises(ParameterError, match="broken.yaml: not valid YAML"):
        load_world(p)
    with pytest.raises(ParameterError, match="cannot read world file"):
        load_world(tmp_path / "missing.yaml")
    p.write_text("- 1\n- 2\n")
    with pytest.raises(ParameterError, match="must be a mapping"):
        load_world(p)


def test_save_and_load_round_trip(tmp_path):
    w = world_from_dict(raw(), "issue.yaml")
    save_world(w, tmp_path / "w.yaml")
    back = load_world(tmp_path / "w.yaml")
    assert back.obstacles == w.obstacles and back.bounds_m == w.bounds_m and back.start == w.start


@pytest.mark.parametrize("name", ["paper-room.yaml", "window-ahead.yaml"])
def test_example_worlds_load(name):
    w = load_world(WORLDS / name)
    assert len(w.windows) >= 1 and w.windows[0].sill_m == pytest.approx(0.13)


def test_window_solids_bound_the_opening():
    w = world_from_dict(raw()).windows[0]
    parts = {s.name.removeprefix("window_0_"): s for s in w.solids()}
    assert set(parts) == {"lower_bar", "post_left", "post_right", "upper_bar", "top_frame"}
    assert parts["lower_bar"].z_top_m == pytest.approx(0.13) and parts["lower_bar"].z_bottom_m == pytest.approx(0.0)
    assert parts["upper_bar"].z_bottom_m == pytest.approx(0.60)
    assert parts["top_frame"].z_top_m == pytest.approx(1.00)
    # the posts' inner faces are width apart, along y for a window with yaw 0
    inner_l = parts["post_left"].center_m[1] - parts["post_left"].half_size_m[1]
    inner_r = parts["post_right"].center_m[1] + parts["post_right"].half_size_m[1]
    assert inner_l - inner_r == pytest.approx(0.70)
    # the centre of the opening is free of every part

    for s in w.solids():
        inside_xy = bool(s.contains_xy(6.0, 3.0))
        assert not (inside_xy and s.z_bottom_m < 0.35 < s.z_top_m)
