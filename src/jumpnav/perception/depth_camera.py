"""A RealSense D435-like depth camera, simulated by ray casting in MuJoCo (no GPU).

One ray per pixel of a pinhole camera (87 deg x 58 deg field of view by default, 64 x 48 rays),
cast with :func:`mujoco.mj_multiRay` from the ``camera_mount`` site at the front of the body,
the camera tilted down by ``tilt_down_rad``. Rays that hit the robot itself are continued past
it (the robot's own geoms never appear in the cloud, whatever their geom groups). Returns
between ``range_min_m`` and ``range_max_m`` are kept; the range gets Gaussian noise with
standard deviation ``noise_coeff_per_m * d**2`` (stereo depth error grows with the square of
the distance: sigma = d^2 * subpixel / (focal * baseline), about 0.0036 d^2 for a D435 at
848 px, 50 mm baseline, 0.08 px subpixel).

Camera frame (like ROS ``camera_link``): x forward along the optical axis, y left, z up.
Points are returned in that frame; :meth:`DepthCamera.mount_transform` gives the fixed
body <- camera transform for putting them in the map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from jumpnav.errors import ModelError, ParameterError


@dataclass(frozen=True)
class DepthCameraParams:
    """Depth camera settings.

    Attributes:
        hfov_rad, vfov_rad: horizontal and vertical field of view [rad].
        width_px, height_px: number of rays across and down (>= 2 each).
        range_min_m, range_max_m: valid depth range [m].
        noise_coeff_per_m: k in sigma = k d^2 [1/m]; 0 for a noiseless camera.
        rate_hz: frames per second [Hz].
        tilt_down_rad: pitch of the optical axis below the body's x axis [rad].
        mount_site: site on the trunk where the camera sits.
        max_self_hits: how many robot geoms one ray may pass through before it is dropped.
    """

    hfov_rad: float = math.radians(87.0)
    vfov_rad: float = math.radians(58.0)
    width_px: int = 64
    height_px: int = 48
    range_min_m: float = 0.2
    range_max_m: float = 4.0
    noise_coeff_per_m: float = 0.0036
    rate_hz: float = 15.0
    tilt_down_rad: float = math.radians(15.0)
    mount_site: str = "camera_mount"
    max_self_hits: int = 4

    def __post_init__(self):
        for k in ("hfov_rad", "vfov_rad"):
            v = getattr(self, k)
            if not (0 < v < math.pi):
                raise ParameterError(f"depth camera: {k} must be in (0, pi), got {v!r}")
        for k in ("width_px", "height_px"):
            v = getattr(self, k)
            if not isinstance(v, (int, np.integer)) or v < 2:
                raise ParameterError(f"depth camera: {k} must be an integer >= 2, got {v!r}")
        if not (0 < self.range_min_m < self.range_max_m and math.isfinite(self.range_max_m)):
            raise ParameterError(f"depth camera: need 0 < range_min_m < range_max_m < inf, got "
                                 f"{self.range_min_m!r}, {self.range_max_m!r}")
        if not (self.noise_coeff_per_m >= 0 and math.isfinite(self.noise_coeff_per_m)):
            raise ParameterError(f"depth camera: noise_coeff_per_m must be >= 0, got {self.noise_coeff_per_m!r}")
        if not (self.rate_hz > 0 and math.isfinite(self.rate_hz)):
            raise ParameterError(f"depth camera: rate_hz must be > 0, got {self.rate_hz!r}")
        if not (-math.pi / 2 < self.tilt_down_rad < math.pi / 2):
            raise ParameterError(f"depth camera: tilt_down_rad must be in (-pi/2, pi/2), got {self.tilt_down_rad!r}")

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz

    @property
    def n_rays(self) -> int:
        return int(self.width_px) * int(self.height_px)

    def ray_directions(self) -> np.ndarray:
        """(height*width, 3) unit ray directions in the camera frame, row-major from top-left."""
        fx = (self.width_px / 2) / math.tan(self.hfov_rad / 2)
        fy = (self.height_px / 2) / math.tan(self.vfov_rad / 2)
        u = np.arange(self.width_px) + 0.5 - self.width_px / 2
        v = np.arange(self.height_px) + 0.5 - self.height_px / 2
        uu, vv = np.meshgrid(u, v)
        d = np.stack([np.ones_like(uu), -uu / fx, -vv / fy], axis=-1).reshape(-1, 3)
        return d / np.linalg.norm(d, axis=1, keepdims=True)


def pitch_matrix(pitch_rad: float) -> np.ndarray:
    """Rotation about y; positive pitch turns x towards -z (nose down)."""
    c, s = math.cos(pitch_rad), math.sin(pitch_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@dataclass(frozen=True)
class DepthFrame:
    """One depth frame.

    Attributes:
        time_s: simulation time of the capture [s].
        points_cam: (N, 3) float32 points in the camera frame [m] (valid returns only).
        true_world_from_camera: (4, 4) the simulator's pose of the camera (ground truth; for
            tests and diagnostics only -- the mapper uses the tracking camera's estimate).
        n_rays: rays cast; n_self: rays that passed through the robot's own geoms.
    """

    time_s: float
    points_cam: np.ndarray
    true_world_from_camera: np.ndarray
    n_rays: int
    n_self: int = 0


class DepthCamera:
    """The simulated depth camera on one compiled model.

    Args:
        model: a model containing the jumpnav robot (a body named ``trunk`` and the mount site).
        params: camera settings.
        seed: seed of the noise generator.
    """

    def __init__(self, model: mujoco.MjModel, params: DepthCameraParams = DepthCameraParams(), seed: int = 0):
        self.model = model
        self.params = params
        self.rng = np.random.default_rng(seed)
        try:
            self.site_id = model.site(params.mount_site).id
            self.trunk_id = model.body("trunk").id
        except KeyError as e:
            raise ModelError(f"depth camera: the model has no {e}; expected site {params.mount_site!r} on 'trunk'") from None
        robot_bodies = {self.trunk_id}
        for b in range(1, model.nbody):
            if model.body_parentid[b] in robot_bodies:
                robot_bodies.add(b)
        self.is_robot_geom = np.isin(model.geom_bodyid, list(robot_bodies))
        self._dirs_cam = params.ray_directions()
        self._next_time_s = -math.inf
        site_body = model.site_bodyid[self.site_id]
        if site_body != self.trunk_id:
            raise ModelError(f"depth camera: site {params.mount_site!r} is not on the trunk")
        body_from_site = np.eye(4)
        body_from_site[:3, 3] = model.site_pos[self.site_id]
        q = model.site_quat[self.site_id]
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, q)
        body_from_site[:3, :3] = R.reshape(3, 3)
        tilt = np.eye(4)
        tilt[:3, :3] = pitch_matrix(params.tilt_down_rad)
        self._body_from_camera = body_from_site @ tilt

    def mount_transform(self) -> np.ndarray:
        """(4, 4) trunk-body <- camera transform (fixed)."""
        return self._body_from_camera.copy()

    def world_from_camera(self, data: mujoco.MjData) -> np.ndarray:
        """(4, 4) the simulator's pose of the camera (needs ``mj_kinematics``/``mj_forward``)."""
        T = np.eye(4)
        T[:3, :3] = data.xmat[self.trunk_id].reshape(3, 3)
        T[:3, 3] = data.xpos[self.trunk_id]
        return T @ self._body_from_camera

    def due(self, time_s: float) -> bool:
        """Whether a frame is due at ``time_s`` at the camera's rate."""
        return time_s + 1e-12 >= self._next_time_s

    def maybe_capture(self, data: mujoco.MjData) -> DepthFrame | None:
        """A frame if one is due at ``data.time`` (the rate is kept), else None."""
        if not self.due(data.time):
            return None
        frame = self.capture(data)
        nxt = self._next_time_s + self.params.period_s
        self._next_time_s = nxt if nxt > data.time else data.time + self.params.period_s
        return frame

    def capture(self, data: mujoco.MjData) -> DepthFrame:
        """Cast every ray now and return the noisy point cloud in the camera frame."""
        p = self.params
        T = self.world_from_camera(data)
        origin = T[:3, 3].copy()
        dirs_w = self._dirs_cam @ T[:3, :3].T
        n = p.n_rays
        geomid = np.full(n, -1, dtype=np.int32)
        dist = np.full(n, -1.0)
        mujoco.mj_multiRay(self.model, data, origin, np.ascontiguousarray(dirs_w).reshape(-1), None, True, self.trunk_id,
                           geomid, dist, None, n, p.range_max_m)
        self_hits = np.flatnonzero((geomid >= 0) & self.is_robot_geom[np.maximum(geomid, 0)])
        gid1 = np.zeros(1, dtype=np.int32)
        for i in self_hits:
            travelled = 0.0
            d_i, g_i = dist[i], geomid[i]
            for _ in range(p.max_self_hits):
                if g_i < 0 or not self.is_robot_geom[g_i]:
                    break
                travelled += d_i + 1e-5
                start = origin + travelled * dirs_w[i]
                d_i = mujoco.mj_ray(self.model, data, start, dirs_w[i], None, True, self.model.geom_bodyid[g_i], gid1)
                g_i = int(gid1[0]) if d_i >= 0 else -1
            if g_i >= 0 and not self.is_robot_geom[g_i]:
                dist[i], geomid[i] = travelled + d_i, g_i
            else:
                dist[i], geomid[i] = -1.0, -1
        valid = (geomid >= 0) & (dist >= p.range_min_m) & (dist <= p.range_max_m)
        d = dist[valid]
        if p.noise_coeff_per_m > 0 and d.size:
            d = d + self.rng.normal(0.0, 1.0, d.size) * p.noise_coeff_per_m * d**2
        keep = (d >= p.range_min_m) & (d <= p.range_max_m)
        pts = (self._dirs_cam[valid][keep] * d[keep, None]).astype(np.float32)
        return DepthFrame(time_s=float(data.time), points_cam=pts, true_world_from_camera=T, n_rays=n,
                          n_self=int(self_hits.size))
