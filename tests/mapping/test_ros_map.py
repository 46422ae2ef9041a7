"""map_server files and heights.npz, read back byte by byte."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from jumpnav.mapping import Cell, GridSpec, TerrainParams
from jumpnav.mapping.ros_map import read_heights, read_map_yaml, read_pgm, write_map_files
from jumpnav.mapping.terrain import TerrainMaps


def asymmetric_maps() -> TerrainMaps:
    grid = GridSpec((-1.5, 2.0), 0.1, (4, 6))
    occ = np.full((4, 6), Cell.FREE, dtype=np.int8)
    occ[0, 0] = Cell.OCCUPIED          # lower-left of the map
    occ[3, 5] = Cell.UNKNOWN           # upper-right of the map
    occ[3, 0] = Cell.OCCUPIED          # upper-left
    tiles = grid.coarsened(2)
    h = np.array([[0.3, 0.0, 0.13], [np.nan, 0.0, 0.0]])
    c = np.array([[np.inf, np.inf, 0.6], [np.nan, np.inf, np.inf]])
    return TerrainMaps(grid, occ, np.zeros((4, 6)), np.zeros((4, 6)), tiles, h, c, TerrainParams())


def test_pgm_header_values_and_row_flip(tmp_path):
    files = write_map_files(asymmetric_maps(), tmp_path)
    raw = files["pgm"].read_bytes()
    assert raw.startswith(b"P5\n")
    lines = raw.split(b"\n")
    assert lines[1].startswith(b"#") and lines[2] == b"6 4" and lines[3] == b"255"
    img = read_pgm(files["pgm"])
    assert img.shape == (4, 6) and set(np.unique(img)) == {0, 205, 254}
    # map_saver writes the highest-y row first
    assert img[3, 0] == 0 and img[0, 0] == 0 and img[0, 5] == 205 and img[3, 5] == 254
    assert len(raw) == len(b"\n".join(lines[:4])) + 1 + 24


def test_yaml_fields(tmp_path):
    files = write_map_files(asymmetric_maps(), tmp_path)
    meta = yaml.safe_load(files["yaml"].read_text())
    assert meta == {"image": "map.pgm", "mode": "trinary", "resolution": 0.1, "origin": [-1.5, 2.0, 0.0],
                    "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}


def test_read_back_with_map_server_thresholds(tmp_path):
    m = asymmetric_maps()
    files = write_map_files(m, tmp_path)
    occ, grid, _ = read_map_yaml(files["yaml"])
    assert np.array_equal(occ, m.occupancy)
    assert grid.origin_m == (-1.5, 2.0) and grid.resolution_m == 0.1 and grid.shape == (4, 6)


def test_heights_npz(tmp_path):
    m = asymmetric_maps()
    files = write_map_files(m, tmp_path)
    with np.load(files["heights"]) as z:
        assert set(z.files) == {"height", "clearance", "resolution", "origin"}
        assert float(z["resolution"]) == pytest.approx(0.2)
        np.testing.assert_array_equal(z["origin"], [-1.5, 2.0])
    h, c, grid = read_heights(files["heights"])
    np.testing.assert_array_equal(h, m.height)  # NaN where unknown (array_equal treats NaN == NaN here)
    assert np.isnan(h[1, 0]) and np.isinf(c[0, 0]) and c[0, 2] == 0.6 and grid.shape == (2, 3)


def test_map_yaml_goes_through_the_strict_reader(tmp_path):
    """A map file with a duplicate key, or that is not a mapping, is refused naming the file."""
    from jumpnav.errors import ParameterError
    from jumpnav.mapping.ros_map import read_map_yaml

    dup = tmp_path / "map.yaml"
    dup.write_text("image: map.pgm\nresolution: 0.1\nresolution: 0.2\n")
    with pytest.raises(ParameterError, match=r"map.yaml: duplicate key 'resolution'"):
        read_map_yaml(dup)
    seq = tmp_path / "list.yaml"
    seq.write_text("- 1\n- 2\n")
    with pytest.raises(ParameterError, match=r"list.yaml: a map file is a YAML mapping"):
        read_map_yaml(seq)
