"""``jumpnav map scan|from-bag``: outputs on success; exit code 2 and no result files on bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from jumpnav.cli.main import main
from jumpnav.mapping import Cell
from jumpnav.mapping.ros_map import read_heights, read_map_yaml

WORLDS = Path(__file__).resolve().parents[2] / "worlds"


def test_scan_then_from_bag(tmp_path, capsys):
    out, bag = tmp_path / "scan", tmp_path / "scan.bag"
    assert main(["map", "scan", str(WORLDS / "window-ahead.yaml"), "--out", str(out), "--bag", str(bag), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["frames"] > 50 and summary["occupied_cells"] > 0
    for name in ("map.pgm", "map.yaml", "heights.npz", "maps.png"):
        assert (out / name).stat().st_size > 0
    occ, grid, meta = read_map_yaml(out / "map.yaml")
    assert grid.shape == (20, 40) and meta["resolution"] == 0.1
    h, c, tiles = read_heights(out / "heights.npz")
    assert tiles.shape == (10, 20) and np.nanmax(h) > 0.5
    out2 = tmp_path / "bag"
    assert main(["map", "from-bag", str(bag), "--cloud-topic", "/camera/depth/points", "--odom-topic", "/odom",
                 "--out", str(out2), "--bounds", "0", "0", "4", "2"]) == 0
    occ2, _, _ = read_map_yaml(out2 / "map.yaml")
    assert np.array_equal(occ, occ2)


def test_bad_inputs_exit_2_and_leave_no_results(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text((WORLDS / "window-ahead.yaml").read_text().replace("goal: [3.5, 1.0]", "goal: [5.5, 1.0]"))
    out = tmp_path / "o"
    assert main(["map", "scan", str(bad), "--out", str(out)]) == 2
    assert "goal [5.5, 1] is outside the bounds" in capsys.readouterr().err
    assert not out.exists()
    assert main(["map", "from-bag", str(tmp_path / "missing.bag"), "--cloud-topic", "/c", "--odom-topic", "/o",
                 "--out", str(out)]) == 2
    assert "bag not found" in capsys.readouterr().err and not out.exists()
    bag = tmp_path / "s.bag"
    assert main(["map", "scan", str(WORLDS / "window-ahead.yaml"), "--out", str(tmp_path / "s"), "--bag", str(bag),
                 "--rays", "8x6"]) == 0
    capsys.readouterr()
    assert main(["map", "from-bag", str(bag), "--cloud-topic", "/nope", "--odom-topic", "/odom", "--out", str(out)]) == 2
    assert "no cloud topic '/nope'" in capsys.readouterr().err and not out.exists()


def test_from_bag_reports_the_range_drops_and_maps_a_far_window_with_max_range(tmp_path, capsys):
    from mapping.test_rosbag import window_bag

    bag, n = window_bag(tmp_path / "window4m")
    args = ["map", "from-bag", str(bag), "--cloud-topic", "/camera/depth/points", "--odom-topic", "/odom"]
    assert main(args + ["--out", str(tmp_path / "default"), "--json"]) == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out)
    assert summary["beyond_max_range_dropped"] == 4 * n["window"] and summary["occupied_cells"] == 0
    assert f"points not used (of {summary['points']}): {4 * n['window']} beyond the 3.5 m range limit" in cap.err
    assert "--max-range" in cap.err
    assert main(args + ["--out", str(tmp_path / "far"), "--max-range", "5", "--json"]) == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out)
    assert summary["beyond_max_range_dropped"] == 0 and summary["outside_dropped"] == 0
    assert summary["max_range_m"] == 5.0 and summary["extent_m"][2] >= 5.2
    occ, grid, _ = read_map_yaml(tmp_path / "far" / "map.yaml")
    r, c = grid.cell_of(5.21, 2.0)
    assert occ[r, c] == Cell.OCCUPIED
    assert "points not used" not in cap.err


def test_from_bag_refuses_a_bad_range(tmp_path, capsys):
    from mapping.test_rosbag import window_bag

    bag, _ = window_bag(tmp_path / "w")
    out = tmp_path / "o"
    with pytest.raises(SystemExit) as e:
        main(["map", "from-bag", str(bag), "--cloud-topic", "/camera/depth/points", "--odom-topic", "/odom",
              "--out", str(out), "--max-range", "-1"])
    assert e.value.code == 2 and "--max-range" in capsys.readouterr().err and not out.exists()
