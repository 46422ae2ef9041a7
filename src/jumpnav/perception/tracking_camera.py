"""A RealSense T265-like tracking camera: the body's pose and velocity with noise and drift.

The estimate follows the paper's observed state [x, y, z, yaw] and its rates (plus roll and
pitch, which a VIO gets from gravity and which the mapper needs to put a cloud in the map).
Errors:

* white noise on every output (``*_noise_*`` standard deviations);
* a slow drift of x, y, z and yaw: a random walk in the distance travelled
  (``drift_*_per_sqrt_m``: after travelling s metres the drift's standard deviation is
  ``drift * sqrt(s)``) plus a small random walk in time while standing still
  (``drift_xy_per_sqrt_s``). T265's published drift is under 1 % of the distance.

``TrackingCameraParams.perfect()`` turns every error off (``--perfect-sensing``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import mujoco
import numpy as np

from jumpnav.errors import ModelError, ParameterError
from jumpnav.rotations import rotation_rpy, rpy_from_rotation
from jumpnav.validation import require_nonnegative


@dataclass(frozen=True)
class TrackingCameraParams:
    """Noise and drift of the tracking camera (standard deviations; 0 turns one off).

    Attributes:
        position_noise_m, yaw_noise_rad, tilt_noise_rad: white noise of x/y/z, yaw, roll/pitch.
        velocity_noise_m_s, yaw_rate_noise_rad_s: white noise of the linear velocity and yaw rate.
        drift_xy_per_sqrt_m, drift_z_per_sqrt_m, drift_yaw_per_sqrt_m: random-walk drift per
            sqrt(metre travelled) [m/sqrt(m), rad/sqrt(m)].
        drift_xy_per_sqrt_s: random-walk drift of x, y per sqrt(second) [m/sqrt(s)].
        rate_hz: output rate [Hz] (T265: 200 Hz).
    """

    position_noise_m: float = 0.003
    yaw_noise_rad: float = 0.002
    tilt_noise_rad: float = 0.002
    velocity_noise_m_s: float = 0.02
    yaw_rate_noise_rad_s: float = 0.01
    drift_xy_per_sqrt_m: float = 0.01
    drift_z_per_sqrt_m: float = 0.002
    drift_yaw_per_sqrt_m: float = 0.003
    drift_xy_per_sqrt_s: float = 0.0005
    rate_hz: float = 200.0

    def __post_init__(self):
        require_nonnegative(self)
        if self.rate_hz <= 0:
            raise ParameterError(f"tracking camera: rate_hz must be > 0, got {self.rate_hz!r}")

    @classmethod
    def perfect(cls) -> "TrackingCameraParams":
        """No noise, no drift: the estimate equals the simulator's state."""
        return cls(**{f.name: 0.0 for f in fields(cls) if f.name != "rate_hz"})

    @property
    def is_perfect(self) -> bool:
        return all(getattr(self, f.name) == 0 for f in fields(self) if f.name != "rate_hz")


@dataclass(frozen=True)
class PoseEstimate:
    """The tracking camera's output for the trunk body.

    Attributes:
        time_s: time of the estimate [s].
        position_m: (x, y, z) [m]; yaw_rad, roll_rad, pitch_rad [rad].
        velocity_m_s: (vx, vy, vz) in the world frame [m/s]; yaw_rate_rad_s [rad/s].
    """

    time_s: float
    position_m: tuple[float, float, float]
    yaw_rad: float
    roll_rad: float
    pitch_rad: float
    velocity_m_s: tuple[float, float, float]
    yaw_rate_rad_s: float

    @property
    def state(self) -> np.ndarray:
        """The paper's [x, y, z, yaw, xd, yd, zd, yawd]."""
        return np.array([*self.position_m, self.yaw_rad, *self.velocity_m_s, self.yaw_rate_rad_s])

    def is_finite(self) -> bool:
        return bool(np.all(np.isfinite(self.state)) and math.isfinite(self.roll_rad) and math.isfinite(self.pitch_rad))

    def world_from_body(self) -> np.ndarray:
        """(4, 4) pose of the trunk in the map frame."""
        T = np.eye(4)
        T[:3, :3] = rotation_rpy(self.roll_rad, self.pitch_rad, self.yaw_rad)
        T[:3, 3] = self.position_m
        return T


class TrackingCamera:
    """The simulated tracking camera on one compiled model (tracks the ``trunk`` body)."""

    def __init__(self, model: mujoco.MjModel, params: TrackingCameraParams = TrackingCameraParams(), seed: int = 1):
        self.params = params
        self.rng = np.random.default_rng(seed)
        try:
            self.trunk_id = model.body("trunk").id
        except KeyError:
            raise ModelError("tracking camera: the model has no body 'trunk'") from None
        self.drift_xyz = np.zeros(3)
        self.drift_yaw = 0.0
        self._last_pos: np.ndarray | None = None
        self._last_time: float | None = None

    def measure(self, model: mujoco.MjModel, data: mujoco.MjData) -> PoseEstimate:
        """The estimate at ``data.time`` (advances the drift by the distance travelled since the last call)."""
        p = self.params
        pos = data.xpos[self.trunk_id].copy()
        R = data.xmat[self.trunk_id].reshape(3, 3)
        vel6 = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, self.trunk_id, vel6, 0)
        ang, lin = vel6[:3], vel6[3:]
        if self._last_pos is not None:
            ds = float(np.linalg.norm(pos - self._last_pos))
            dt = max(0.0, float(data.time) - (self._last_time or 0.0))
            sxy = math.sqrt(p.drift_xy_per_sqrt_m**2 * ds + p.drift_xy_per_sqrt_s**2 * dt)
            self.drift_xyz += self.rng.normal(0.0, 1.0, 3) * [sxy, sxy, p.drift_z_per_sqrt_m * math.sqrt(ds)]
            self.drift_yaw += self.rng.normal() * p.drift_yaw_per_sqrt_m * math.sqrt(ds)
        self._last_pos, self._last_time = pos, float(data.time)
        roll, pitch, yaw = rpy_from_rotation(R)
        n = self.rng.normal(0.0, 1.0, 10)
        est_pos = pos + self.drift_xyz + n[0:3] * p.position_noise_m
        est_vel = lin + n[3:6] * p.velocity_noise_m_s
        return PoseEstimate(
            time_s=float(data.time), position_m=tuple(float(v) for v in est_pos),
            yaw_rad=float(math.remainder(yaw + self.drift_yaw + n[6] * p.yaw_noise_rad, math.tau)),
            roll_rad=float(roll + n[7] * p.tilt_noise_rad), pitch_rad=float(pitch + n[8] * p.tilt_noise_rad),
            velocity_m_s=tuple(float(v) for v in est_vel), yaw_rate_rad_s=float(ang[2] + n[9] * p.yaw_rate_noise_rad_s))
