"""Map files: the ROS map_server format (``map.pgm`` + ``map.yaml``) and ``heights.npz``.

map_server / map_saver conventions: a binary PGM (P5, maxval 255) with 254 for free, 0 for
occupied and 205 for unknown cells; the image's first row is the map's last row (highest y),
because map_saver writes rows from the top of the image down; the YAML gives the image name,
resolution [m/cell], origin [x, y, yaw] of the lower-left pixel, negate 0, occupied_thresh 0.65
and free_thresh 0.196 (with negate 0 a pixel p reads as occupancy (255 - p) / 255: 0 -> 1.0
occupied, 254 -> 0.004 free, 205 -> 0.196, which is not below free_thresh -> unknown).

``heights.npz``: ``height`` and ``clearance`` of the 0.2 m tiles (rows along y, columns along
x, metres, NaN where unknown, clearance ``inf`` where nothing is overhead), ``resolution`` [m]
and ``origin`` ([x, y] of the lower-left corner of tile (0, 0)).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from jumpnav.errors import ParameterError
from jumpnav.mapping.grid import GridSpec
from jumpnav.mapping.terrain import Cell, TerrainMaps
from jumpnav.world.yaml_file import read_yaml_file

PGM_FREE, PGM_OCCUPIED, PGM_UNKNOWN = 254, 0, 205
OCCUPIED_THRESH, FREE_THRESH = 0.65, 0.196


def occupancy_to_pgm(occupancy: np.ndarray) -> np.ndarray:
    """(rows, cols) Cell values -> (rows, cols) uint8 image, rows flipped as map_saver writes them."""
    img = np.full(occupancy.shape, PGM_UNKNOWN, dtype=np.uint8)
    img[occupancy == Cell.FREE] = PGM_FREE
    img[occupancy == Cell.OCCUPIED] = PGM_OCCUPIED
    return img[::-1].copy()


def pgm_to_occupancy(img: np.ndarray, negate: int = 0, occupied_thresh: float = OCCUPIED_THRESH,
                     free_thresh: float = FREE_THRESH) -> np.ndarray:
    """The inverse, with map_server's trinary thresholds (so any map_server image reads)."""
    p = img.astype(np.float64)
    occ = p / 255.0 if negate else (255.0 - p) / 255.0
    out = np.full(img.shape, Cell.UNKNOWN, dtype=np.int8)
    out[occ > occupied_thresh] = Cell.OCCUPIED
    out[occ < free_thresh] = Cell.FREE
    return out[::-1].copy()


def write_pgm(path: Path, img: np.ndarray, comment: str = "jumpnav occupancy map") -> None:
    rows, cols = img.shape
    header = f"P5\n# {comment}\n{cols} {rows}\n255\n".encode("ascii")
    Path(path).write_bytes(header + np.ascontiguousarray(img, dtype=np.uint8).tobytes())


def read_pgm(path: Path) -> np.ndarray:
    """Read a binary (P5) PGM with maxval 255."""
    raw = Path(path).read_bytes()
    tokens: list[bytes] = []
    i = 0
    while len(tokens) < 4:
        while i < len(raw) and raw[i:i + 1].isspace():
            i += 1
        if raw[i:i + 1] == b"#":
            while i < len(raw) and raw[i:i + 1] != b"\n":
                i += 1
            continue
        j = i
        while j < len(raw) and not raw[j:j + 1].isspace():
            j += 1
        tokens.append(raw[i:j])
        i = j
    magic, cols, rows, maxval = tokens[0], int(tokens[1]), int(tokens[2]), int(tokens[3])
    if magic != b"P5" or maxval != 255:
        raise ParameterError(f"{path}: not a binary 8-bit PGM (magic {magic!r}, maxval {maxval})")
    data = raw[i + 1:i + 1 + rows * cols]
    if len(data) != rows * cols:
        raise ParameterError(f"{path}: PGM data has {len(data)} bytes, expected {rows * cols}")
    return np.frombuffer(data, dtype=np.uint8).reshape(rows, cols).copy()


def write_map_files(maps: TerrainMaps, out_dir: str | Path, name: str = "map") -> dict[str, Path]:
    """Write ``{name}.pgm``, ``{name}.yaml`` and ``heights.npz`` into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pgm, yml, npz = out / f"{name}.pgm", out / f"{name}.yaml", out / "heights.npz"
    write_pgm(pgm, occupancy_to_pgm(maps.occupancy))
    x0, y0 = maps.grid.origin_m
    meta = {"image": pgm.name, "mode": "trinary", "resolution": float(maps.grid.resolution_m),
            "origin": [float(x0), float(y0), 0.0], "negate": 0,
            "occupied_thresh": OCCUPIED_THRESH, "free_thresh": FREE_THRESH}
    yml.write_text(yaml.safe_dump(meta, sort_keys=False, default_flow_style=None))
    np.savez(npz, height=maps.height, clearance=maps.clearance, resolution=np.float64(maps.tiles.resolution_m),
             origin=np.array(maps.tiles.origin_m, dtype=np.float64))
    return {"pgm": pgm, "yaml": yml, "heights": npz}


def read_map_yaml(path: str | Path) -> tuple[np.ndarray, GridSpec, dict]:
    """Read a map_server map: (occupancy Cell values with rows along +y, its grid, the YAML)."""
    path = Path(path)
    meta = read_yaml_file(path, "map file")
    if not isinstance(meta, dict):
        raise ParameterError(f"{path}: a map file is a YAML mapping, got {type(meta).__name__}")
    for k in ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"):
        if k not in meta:
            raise ParameterError(f"{path}: missing key {k}")
    img = read_pgm(path.parent / meta["image"])
    occ = pgm_to_occupancy(img, int(meta["negate"]), float(meta["occupied_thresh"]), float(meta["free_thresh"]))
    grid = GridSpec((float(meta["origin"][0]), float(meta["origin"][1])), float(meta["resolution"]), occ.shape)
    return occ, grid, meta


def read_heights(path: str | Path) -> tuple[np.ndarray, np.ndarray, GridSpec]:
    """Read ``heights.npz``: (height, clearance, tile grid)."""
    with np.load(Path(path)) as z:
        h, c = z["height"], z["clearance"]
        grid = GridSpec(tuple(float(v) for v in z["origin"]), float(z["resolution"]), h.shape)
    return h, c, grid
