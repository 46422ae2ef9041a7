"""Reading and writing world files (YAML).

The format (units m and rad; unknown keys are errors; see ``docs/mapping.md``)::

    name: paper-room                 # optional
    bounds: [0.0, 0.0, 10.0, 6.0]    # xmin, ymin, xmax, ymax of the floor (z = 0)
    start: [1.0, 3.0, 0.0]           # x, y, yaw of the robot
    goal: [9.0, 3.0]                 # x, y
    payload_kg: 2.25                 # optional, default 0
    obstacles:                       # optional: a list ([] or no key for none)
      - box: {center: [4.0, 1.5], size: [0.4, 3.0, 0.6], yaw: 0.0}
      - window: {center: [6.0, 3.0], yaw: 0.0, width: 0.70, sill: 0.13, head: 0.60,
                 depth: 0.05, height: 1.00, post: 0.05}

Every error names the file and the key (``obstacles[1].window.head``). The bounds may cover
at most :data:`jumpnav.world.model.MAX_MAP_CELLS` map cells. The YAML itself is read by
:mod:`jumpnav.world.yaml_file` (no duplicate keys, anchors or aliases; ``1e-1`` is a number).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

from jumpnav.errors import ParameterError
from jumpnav.world.model import WINDOW_DEFAULT_POST_M, WINDOW_DEFAULT_TOP_M, Box, Window, World
from jumpnav.world.yaml_file import dump_yaml, read_yaml_file, short_repr

TOP_KEYS = {"name": False, "bounds": True, "start": True, "goal": True, "payload_kg": False, "obstacles": False}
BOX_KEYS = {"center": True, "size": True, "yaw": False}
WINDOW_KEYS = {"center": True, "yaw": True, "width": True, "sill": True, "head": True, "depth": True,
               "height": False, "post": False}


def load_world(path: str | Path) -> World:
    """Read a world file. Raises :class:`ParameterError` naming the key and the file.

    The YAML is read by :func:`jumpnav.world.yaml_file.read_yaml_file`: binary files,
    directories, duplicate keys and anchors/aliases are refused there.
    """
    return world_from_dict(read_yaml_file(path, "world file"), source=str(path))


def world_from_dict(raw: Any, source: str = "<dict>") -> World:
    """Build a :class:`World` from the parsed YAML mapping (same checks as :func:`load_world`)."""
    if not isinstance(raw, Mapping):
        raise ParameterError(f"{source}: a world file must be a mapping with keys {sorted(TOP_KEYS)}")
    _check_keys(raw, TOP_KEYS, "", source)
    bounds = _numbers(raw["bounds"], 4, "bounds", source)
    start = _numbers(raw["start"], 3, "start", source)
    goal = _numbers(raw["goal"], 2, "goal", source)
    payload = _number(raw.get("payload_kg", 0.0), "payload_kg", source)
    if payload < 0:
        raise ParameterError(f"{source}: payload_kg must be >= 0, got {payload!r}")
    name = raw.get("name", Path(source).stem if source != "<dict>" else "world")
    if not isinstance(name, str) or not name:
        raise ParameterError(f"{source}: name must be a non-empty string, got {short_repr(name)}")
    xmin, ymin, xmax, ymax = bounds
    if not (xmax > xmin and ymax > ymin):
        raise ParameterError(f"{source}: bounds must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin,"
                             f" got {list(bounds)}")
    for key, (x, y) in (("start", start[:2]), ("goal", goal)):
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            raise ParameterError(f"{source}: {key} [{x:g}, {y:g}] is outside the bounds {list(bounds)}")
    obstacles_raw = raw.get("obstacles")  # an empty ``obstacles:`` (null) means none
    if obstacles_raw is None:
        obstacles_raw = []
    if not isinstance(obstacles_raw, list):
        raise ParameterError(f"{source}: obstacles must be a list of '- box:' / '- window:' entries "
                             f"(or [] for none), got {short_repr(obstacles_raw)}")
    obstacles = []
    counts = {"box": 0, "window": 0}
    for i, entry in enumerate(obstacles_raw):
        where = f"obstacles[{i}]"
        if not isinstance(entry, Mapping) or len(entry) != 1:
            raise ParameterError(f"{source}: {where} must be a mapping with exactly one key, 'box' or 'window'")
        kind, body = next(iter(entry.items()))
        if kind not in counts:
            raise ParameterError(f"{source}: {where}: unknown obstacle type {short_repr(kind)}; "
                                 "expected 'box' or 'window'")
        if not isinstance(body, Mapping):
            raise ParameterError(f"{source}: {where}.{kind} must be a mapping of its keys")
        oname = f"{kind}_{counts[kind]}"
        counts[kind] += 1
        obstacles.append(_box(body, f"{where}.box", oname, source) if kind == "box"
                         else _window(body, f"{where}.window", oname, source))
    return World(bounds_m=bounds, start=start, goal_m=goal, obstacles=tuple(obstacles), payload_kg=payload,
                 name=name, source=source)


def _box(body: Mapping, where: str, name: str, source: str) -> Box:
    _check_keys(body, BOX_KEYS, where, source)
    center = _numbers(body["center"], 2, f"{where}.center", source)
    size = _numbers(body["size"], 3, f"{where}.size", source)
    for k, v in zip(("length", "width", "height"), size):
        if v <= 0:
            raise ParameterError(f"{source}: {where}.size: {k} must be > 0, got {v:g}")
    yaw = _number(body.get("yaw", 0.0), f"{where}.yaw", source)
    return Box(center_m=center, size_m=size, yaw_rad=yaw, name=name)


def _window(body: Mapping, where: str, name: str, source: str) -> Window:
    _check_keys(body, WINDOW_KEYS, where, source)
    center = _numbers(body["center"], 2, f"{where}.center", source)
    v = {k: _number(body[k], f"{where}.{k}", source) for k in ("yaw", "width", "sill", "head", "depth")}
    v["post"] = _number(body.get("post", WINDOW_DEFAULT_POST_M), f"{where}.post", source)
    v["height"] = _number(body.get("height", v["head"] + WINDOW_DEFAULT_TOP_M), f"{where}.height", source)
    for k in ("width", "depth", "post"):
        if v[k] <= 0:
            raise ParameterError(f"{source}: {where}.{k} must be > 0, got {v[k]:g}")
    if v["sill"] < 0:
        raise ParameterError(f"{source}: {where}.sill must be >= 0, got {v['sill']:g}")
    if v["head"] <= v["sill"]:
        raise ParameterError(f"{source}: {where}.head ({v['head']:g}) must be above sill ({v['sill']:g})")
    if v["height"] <= v["head"]:
        raise ParameterError(f"{source}: {where}.height ({v['height']:g}) must be above head ({v['head']:g})")
    return Window(center_m=center, yaw_rad=v["yaw"], width_m=v["width"], sill_m=v["sill"], head_m=v["head"],
                  depth_m=v["depth"], height_m=v["height"], post_m=v["post"], name=name)


def _check_keys(table: Mapping, spec: dict[str, bool], where: str, source: str) -> None:
    prefix = f"{where}." if where else ""
    for k in table:
        if k not in spec:
            name = k if isinstance(k, str) and len(k) <= 80 else short_repr(k)
            raise ParameterError(f"{source}: unknown key {prefix}{name}; expected one of {sorted(spec)}")
    for k, required in spec.items():
        if required and k not in table:
            raise ParameterError(f"{source}: missing key {prefix}{k}")


def _number(v: Any, key: str, source: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParameterError(f"{source}: {key} must be a number, got {short_repr(v)}")
    x = float(v)
    if not math.isfinite(x):
        raise ParameterError(f"{source}: {key} must be finite, got {v!r}")
    return x


def _numbers(v: Any, n: int, key: str, source: str) -> tuple[float, ...]:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise ParameterError(f"{source}: {key} must be a list of {n} numbers, got {short_repr(v)}")
    return tuple(_number(x, f"{key}[{i}]", source) for i, x in enumerate(v))


def world_to_dict(world: World) -> dict:
    """The world as a mapping in the file format (round-trips through :func:`world_from_dict`)."""
    out: dict[str, Any] = {"name": world.name, "bounds": list(world.bounds_m), "start": list(world.start),
                           "goal": list(world.goal_m)}
    if world.payload_kg:
        out["payload_kg"] = world.payload_kg
    obs = []
    for o in world.obstacles:
        if isinstance(o, Box):
            obs.append({"box": {"center": list(o.center_m), "size": list(o.size_m), "yaw": o.yaw_rad}})
        else:
            obs.append({"window": {"center": list(o.center_m), "yaw": o.yaw_rad, "width": o.width_m,
                                   "sill": o.sill_m, "head": o.head_m, "depth": o.depth_m,
                                   "height": o.height_m, "post": o.post_m}})
    if obs:
        out["obstacles"] = obs
    return out


def save_world(world: World, path: str | Path) -> None:
    """Write a world file."""
    Path(path).write_text(dump_yaml(world_to_dict(world)))
