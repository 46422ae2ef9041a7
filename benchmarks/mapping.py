"""Mapping benchmarks: map update throughput (vs Open3D's voxel_down_sample on the same cloud,
same run, one core) and map accuracy on known worlds scanned with the simulated sensors.

    PYTHONPATH=src python -m benchmarks.mapping      # writes benchmarks/results/mapping.md
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"  # one core, for us and for Open3D

import math  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from jumpnav.mapping.evaluate import centre_under, compare_to_world  # noqa: E402
from jumpnav.mapping.scan import scan_world  # noqa: E402
from jumpnav.mapping.voxel_grid import VoxelGrid  # noqa: E402
from jumpnav.robot.params import load_params  # noqa: E402
from jumpnav.world import load_world  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "mapping.md"
BOUNDS = (0.0, 0.0, 10.0, 6.0)
SEEDS = range(5)


def _open3d():
    """Import Open3D (its wheel needs libusb; the libusb-package wheel provides one)."""
    try:
        import open3d as o3d
        return o3d, ""
    except ImportError as first:
        try:
            import ctypes

            import libusb_package

            ctypes.CDLL(str(libusb_package.get_library_path()), mode=ctypes.RTLD_GLOBAL)
            import open3d as o3d
            return o3d, ""
        except Exception as e:  # noqa: BLE001 - report why the peer is missing
            return None, f"{first}; {e}"


def _best(fn, repeat=7) -> float:
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def synthetic_cloud(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A depth-camera-like cloud in the sensor frame (float32, up to 4 m ahead) and its pose."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.3, 4.0, n)
    az = rng.uniform(-0.76, 0.76, n)
    el = rng.uniform(-0.5, 0.5, n)
    pts = np.stack([d * np.cos(el) * np.cos(az), d * np.cos(el) * np.sin(az), d * np.sin(el)], axis=1)
    T = np.eye(4)
    c, s = math.cos(0.3), math.sin(0.3)
    T[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.array(
        [[math.cos(0.26), 0, math.sin(0.26)], [0, 1, 0], [-math.sin(0.26), 0, math.cos(0.26)]])
    T[:3, 3] = [3.0, 2.5, 0.33]
    return pts.astype(np.float32), T


def _interleaved(fns: dict, repeat: int = 15) -> dict:
    """Best time of each function, run in turn (so that a busy machine slows all alike)."""
    best = {k: math.inf for k in fns}
    for _ in range(repeat):
        for k, fn in fns.items():
            t = time.perf_counter()
            fn()
            best[k] = min(best[k], time.perf_counter() - t)
    return best


def throughput() -> dict:
    o3d, why = _open3d()
    out: dict = {"open3d": None if o3d is None else o3d.__version__, "open3d_error": why, "rows": []}
    for n in (300_000, 3_000_000):
        pts, T = synthetic_cloud(n)
        world = (pts.astype(np.float64) @ T[:3, :3].T + T[:3, 3]).astype(np.float32)
        vg = VoxelGrid.covering(BOUNDS)
        fns = {"ours_sensor_frame_s": lambda: vg.integrate(pts, T), "ours_map_frame_s": lambda: vg.integrate(world)}
        if o3d is not None:
            pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(world.astype(np.float64)))
            fns["o3d_s"] = lambda: pcd.voxel_down_sample(0.1)
            fns["o3d_with_conversion_s"] = lambda: o3d.geometry.PointCloud(
                o3d.utility.Vector3dVector(world.astype(np.float64))).voxel_down_sample(0.1)
        row = {"n": n, **_interleaved(fns, repeat=15 if n < 1_000_000 else 9)}
        out["rows"].append(row)
    # one D435-like frame (64 x 48 rays) at a time, as the mapper gets them
    pts, T = synthetic_cloud(64 * 48, seed=1)
    vg = VoxelGrid.covering(BOUNDS)
    out["frame_s"] = _best(lambda: vg.integrate(pts, T), repeat=200)
    return out


def accuracy() -> list[dict]:
    rows = []
    params = load_params()
    for name in ("window-ahead", "mapping-check", "paper-room"):
        w = load_world(ROOT / "worlds" / f"{name}.yaml")
        for seed in SEEDS:
            t = time.perf_counter()
            res = scan_world(w, params, seed=seed)
            maps = res.mapper.maps()
            t_scan = time.perf_counter() - t
            s = compare_to_world(maps, w)
            # the 2.5D tiles (z_obs, the paper's map) whose centre is under a box
            tile_err = []
            for b in w.boxes:
                under = centre_under(maps.tiles, b.solids()[0]) & np.isfinite(maps.height)
                tile_err += list(np.abs(maps.height[under] - b.height_m))
            rows.append({"world": name, "seed": seed, "frames": res.n_frames, "scan_s": t_scan, "score": s,
                         "tile_err": tile_err, "drift_m": float(np.linalg.norm(
                             np.array(res.estimated_path[-1][:2]) - np.array(res.true_path[-1][:2])))})
    return rows


def _fmt_rate(n, t):
    return f"{n / t / 1e6:.1f} M/s"


def report(tp: dict, acc: list[dict]) -> str:
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    L = ["# Mapping benchmarks", "",
         f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average {load} at the end "
         f"of the run; Python {platform.python_version()}, numpy {np.__version__}, Open3D {tp['open3d'] or 'n/a'}; "
         "one core (OMP/BLAS threads = 1). Produced by `python -m benchmarks.mapping`.", "",
         "## Map update throughput", "",
         "Our update = transform (sensor frame) + range limits + floor/obstacle split + per-voxel 1 cm z "
         "histogram (counts, z min/max), 0.1 m voxels, 10 x 6 x 2 m map; synthetic D435-like cloud up to 4 m. Peer: Open3D's `voxel_down_sample(0.1)` on the same cloud "
         "(already an Open3D cloud, in the map frame); each the best of 9-15 runs, ours and Open3D's taken in turn. "
         "The machine is shared (2 cores, several jobs), so absolute rates vary from run to run; the ratio is "
         "the steadier figure.", ""]
    if tp["open3d"] is None:
        L += [f"Open3D could not be imported: `{tp['open3d_error']}` -- no ratio.", ""]
    L += ["| points | ours, sensor frame | ours, map frame | Open3D voxel_down_sample | Open3D incl. numpy->Open3D | ours (sensor) / Open3D |",
          "|---:|---:|---:|---:|---:|---:|"]
    for r in tp["rows"]:
        n = r["n"]
        o3 = _fmt_rate(n, r["o3d_s"]) if "o3d_s" in r else "n/a"
        o3c = _fmt_rate(n, r["o3d_with_conversion_s"]) if "o3d_s" in r else "n/a"
        ratio = f"{r['o3d_s'] / r['ours_sensor_frame_s']:.2f}x" if "o3d_s" in r else "n/a"
        L.append(f"| {n:,} | {_fmt_rate(n, r['ours_sensor_frame_s'])} | {_fmt_rate(n, r['ours_map_frame_s'])} | "
                 f"{o3} | {o3c} | {ratio} |")
    fr = tp["frame_s"]
    L += ["", f"One 64 x 48 frame (3,072 points): {fr * 1e6:.0f} us per update ({1 / fr:,.0f} frames/s; "
          f"{3072 / fr / 1e6:.1f} M points/s).", "",
          "Target: >= 20 M points/s on one core.", "",
          "## Accuracy on known worlds", "",
          "Each world is scanned along the straight line start -> goal (`jumpnav map scan` defaults: 64 x 48 rays, "
          "15 Hz, 0.5 m/s, camera tilted 15 deg down, range noise 0.0036 d^2, tracking noise and drift on), "
          f"seeds {SEEDS.start}..{SEEDS.stop - 1}. Cells are 0.1 m; a box cell is one whose centre is under the box.", "",
          "| world | seed | frames | scan [s] | end drift [m] | tall-box cells | free (wrong) | occupied | unknown | "
          "low-box cells observed | cell height err max [m] | tile z_obs err max / median [m] | sill err [m] | "
          "head err [m] | posts occ. | open crossings | phantom cells |",
          "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in acc:
        s = r["score"]
        bx = s["boxes"]
        tall = [b for b in bx if b["should_be_occupied"]]
        low = [b for b in bx if not b["should_be_occupied"]]
        cells = sum(b["cells"] for b in tall)
        wrong_free = sum(b["free"] for b in tall)
        occ = sum(b["occupied"] for b in tall)
        unk = sum(b["unknown"] for b in tall)
        low_seen = f"{sum(b['cells'] - b['unknown'] for b in low)}/{sum(b['cells'] for b in low)}" if low else "-"
        herr = max((b["max_height_error_m"] for b in bx if not math.isnan(b["max_height_error_m"])), default=float("nan"))
        te = r["tile_err"]
        win = s["windows"][0] if s["windows"] else {}
        L.append(f"| {r['world']} | {r['seed']} | {r['frames']} | {r['scan_s']:.2f} | {r['drift_m']:.3f} | {cells} | "
                 f"{wrong_free} | {occ} | {unk} | {low_seen} | {herr:.3f} | {max(te):.3f} / {np.median(te):.3f} | "
                 f"{win.get('opening_sill_max_error_m', float('nan')):.3f} | {win.get('opening_head_max_error_m', float('nan')):.3f} | "
                 f"{win.get('post_occupied', 0)}/{win.get('post_cells', 0)} | {sum(b['open_crossings'] for b in tall)} | "
                 f"{s['phantom_obstacle_cells']} |")
    L += ["", "Columns: *tall-box cells*: cells under boxes taller than the jumpable height (0.15 m); *free (wrong)*: "
          "those that came out FREE (must be 0); *low-box cells observed*: cells under jumpable boxes (FREE, with "
          "their height in the 2.5D map) that were observed; "
          "*unknown*: never observed (the far side and the inside of a box that the camera, at 0.33 m, cannot see over); "
          "*cell height err*: largest |height - box height| over the observed box cells; *tile z_obs err*: the same "
          "on the 0.2 m tiles of the 2.5D map; *sill / head err*: the window's lower bar and upper bar as "
          "`TerrainMaps.opening_near` reads them at five points across the opening; *phantom cells*: observed cells "
          "with an obstacle farther than one cell from every solid; *open crossings*: straight lanes across a tall box "
          "(both axes, every 5 cm) that run on FREE cells only -- a hole a planner could use (must be 0; this also "
          "judges the 0.1 m walls of paper-room, whose cells straddle the wall's faces).", ""]
    return "\n".join(L) + "\n"


def main() -> None:
    tp = throughput()
    acc = accuracy()
    text = report(tp, acc)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
