"""The reference a jump controller plays: an optimized planar trajectory, validated and
resampled at the control rate.

A trajectory directory (written by ``jumpnav jump optimize``) holds ``trajectory.npz`` with

    t (N) [s], q (N x 7), qd (N x 7) in the planar model's order
    (x, z, pitch, front hip, front knee, back hip, back knee) [m, rad, m/s, rad/s],
    tau (N x 4) lumped torques (front hip, front knee, back hip, back knee) [N m],
    grf (N x 4) ground forces (front x, front z, back x, back z) [N],
    phase (N) in 1..4 (all feet, rear feet, flight, landing),
    points (N x 6 x 2) key points (x, z) [m], obstacles (K x 4) bars (xmin, xmax, zmin, zmax) [m].

:func:`load_reference` refuses a file before anything moves (a :class:`ParameterError` naming
the array and what was expected) when an array is missing or has the wrong shape, holds NaN
or infinity, when time does not increase, when phases are out of order, or when a torque is
beyond the lumped limits (twice one leg's, including the torque-speed curve at the
trajectory's own joint speeds).

Paper section VI-A: "the reference joint trajectory and torque input are then linearly
interpolated with a 1 kHz sample rate"; :meth:`JumpReference.resample` does that once, so the
controller only indexes arrays at run time.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.robot.params import RobotParams

TRAJECTORY_FILE = "trajectory.npz"
PHASE_NAMES = {1: "all_feet", 2: "rear_feet", 3: "flight", 4: "landing"}
"""Phase numbers of the trajectory and their names (paper section III-B)."""
LUMPED_JOINTS = ("front_hip", "front_knee", "back_hip", "back_knee")
TORQUE_TOLERANCE = 1e-3
"""Relative tolerance on the torque limits [-] (the optimizer's constraint tolerance)."""

# name -> shape, with "N" for the number of samples and "K" for the number of bars
_SHAPES: dict[str, tuple] = {
    "t": ("N",),
    "q": ("N", 7),
    "qd": ("N", 7),
    "tau": ("N", 4),
    "grf": ("N", 4),
    "phase": ("N",),
    "points": ("N", 6, 2),
    "obstacles": ("K", 4),
}


@dataclass(frozen=True)
class JumpReference:
    """A validated jump trajectory (arrays as in the module docstring).

    Attributes:
        t_s: (N) sample times [s], strictly increasing, starting anywhere.
        q, qd: (N, 7) planar coordinates and speeds.
        tau_nm: (N, 4) lumped joint torques [N m].
        grf_n: (N, 4) ground forces [N].
        phase: (N) phase numbers 1..4, non-decreasing.
        points_m: (N, 6, 2) key points.
        obstacles_m: (K, 4) bar rectangles (xmin, xmax, zmin, zmax).
        source: where it was read from.
    """

    t_s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau_nm: np.ndarray
    grf_n: np.ndarray
    phase: np.ndarray
    points_m: np.ndarray
    obstacles_m: np.ndarray
    source: str = ""

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    def phase_start_s(self, phase: int) -> float:
        """Time since the start of the trajectory at which ``phase`` begins [s].

        A phase boundary lies between the last sample of one phase and the first of the
        next; the first sample of the phase is taken as its start.
        """
        idx = np.flatnonzero(self.phase == phase)
        if idx.size == 0:
            raise ParameterError(f"{self.source}: trajectory has no phase {phase} ({PHASE_NAMES[phase]})")
        return float(self.t_s[idx[0]] - self.t_s[0])

    def phase_durations_s(self) -> dict[str, float]:
        """Duration of each phase [s], from phase start to the next phase's start."""
        starts = [self.phase_start_s(p) for p in (1, 2, 3, 4)] + [self.duration_s]
        return {PHASE_NAMES[p]: starts[p] - starts[p - 1] for p in (1, 2, 3, 4)}

    def resample(self, dt_s: float) -> "ResampledReference":
        """Linear interpolation of q, qd, tau and the contact forces on a uniform grid of step ``dt_s`` [s]."""
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise ParameterError(f"resampling step must be a positive time in s, got {dt_s!r}")
        t = self.t_s - self.t_s[0]
        n = int(np.floor(t[-1] / dt_s + 1e-9)) + 1
        grid = np.arange(n) * dt_s
        interp = lambda a: np.stack([np.interp(grid, t, a[:, j]) for j in range(a.shape[1])], axis=1)
        # the phase of a grid point is the phase of the interval it lies in
        k = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, len(t) - 1)
        return ResampledReference(
            dt_s=float(dt_s),
            t_s=grid,
            q=interp(self.q),
            qd=interp(self.qd),
            tau_nm=interp(self.tau_nm),
            grf_n=interp(self.grf_n),
            phase=self.phase[k].astype(int),
            landing_start_s=self.phase_start_s(4),
            flight_start_s=self.phase_start_s(3),
        )


@dataclass(frozen=True)
class ResampledReference:
    """The reference on a uniform grid (paper: 1 kHz). Times are from the trajectory's start."""

    dt_s: float
    t_s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau_nm: np.ndarray
    grf_n: np.ndarray
    phase: np.ndarray
    landing_start_s: float
    flight_start_s: float

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])

    def index(self, t_s: float) -> int:
        """Grid index at time ``t_s`` since the start (clamped to the grid)."""
        return min(max(int(round(t_s / self.dt_s)), 0), len(self.t_s) - 1)


def trajectory_path(path: str | Path) -> Path:
    """The trajectory file of a directory (or the file itself)."""
    p = Path(path)
    return p / TRAJECTORY_FILE if p.is_dir() else p


def load_reference(path: str | Path, params: RobotParams) -> JumpReference:
    """Read and validate a trajectory directory (or ``trajectory.npz`` file).

    Raises:
        ParameterError: the file is missing or unreadable, or fails a check of
            :func:`validate_arrays` (the message names the array and the expectation).
    """
    f = trajectory_path(path)
    if not f.is_file():
        raise ParameterError(f"{f}: trajectory file not found (expected {TRAJECTORY_FILE} in the directory)")
    try:
        with np.load(f, allow_pickle=False) as z:
            arrays = {k: np.array(z[k]) for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile) as e:
        raise ParameterError(f"{f}: not a readable .npz trajectory: {e}") from None
    return validate_arrays(arrays, params, source=str(f))


def validate_arrays(arrays: dict, params: RobotParams, source: str = "<arrays>") -> JumpReference:
    """Check a dict of trajectory arrays and build a :class:`JumpReference`."""
    missing = [k for k in _SHAPES if k not in arrays]
    if missing:
        raise ParameterError(f"{source}: missing array(s) {', '.join(missing)}; a trajectory needs "
                             f"{', '.join(_SHAPES)}")
    sizes: dict[str, int] = {}
    out = {}
    for name, shape in _SHAPES.items():
        a = np.asarray(arrays[name])
        if not np.issubdtype(a.dtype, np.number) or np.issubdtype(a.dtype, np.complexfloating):
            raise ParameterError(f"{source}: array {name!r} must be real numbers, got dtype {a.dtype}")
        expected = "(" + ", ".join(str(s) for s in shape) + ")"
        if a.ndim != len(shape):
            raise ParameterError(f"{source}: array {name!r} has shape {a.shape}, expected {expected}")
        for dim, want in zip(a.shape, shape):
            if isinstance(want, str):
                got = sizes.setdefault(want, dim)
                if dim != got:
                    raise ParameterError(f"{source}: array {name!r} has shape {a.shape}, expected {expected} "
                                         f"with {want} = {got} (from array 't')")
            elif dim != want:
                raise ParameterError(f"{source}: array {name!r} has shape {a.shape}, expected {expected}")
        a = a.astype(float)
        bad = ~np.isfinite(a)
        if bad.any():
            first = np.argwhere(bad)[0]
            raise ParameterError(f"{source}: array {name!r} holds NaN or infinite values "
                                 f"({int(bad.sum())} of them, first at index {tuple(int(i) for i in first)})")
        out[name] = a
    n = sizes["N"]
    if n < 2:
        raise ParameterError(f"{source}: a trajectory needs at least 2 samples, got {n}")
    dt = np.diff(out["t"])
    if np.any(dt <= 0):
        k = int(np.flatnonzero(dt <= 0)[0])
        raise ParameterError(f"{source}: time must increase strictly; t[{k}] = {out['t'][k]:.6g} s and "
                             f"t[{k + 1}] = {out['t'][k + 1]:.6g} s")
    phase = out["phase"]
    if np.any(phase != np.round(phase)) or np.any((phase < 1) | (phase > 4)):
        raise ParameterError(f"{source}: array 'phase' must hold the integers 1..4 "
                             f"(all feet, rear feet, flight, landing), got values {np.unique(phase)}")
    phase = phase.astype(int)
    if np.any(np.diff(phase) < 0) or np.any(np.diff(phase) > 1):
        k = int(np.flatnonzero((np.diff(phase) < 0) | (np.diff(phase) > 1))[0])
        raise ParameterError(f"{source}: phases must run 1, 2, 3, 4 in order; phase goes from {phase[k]} "
                             f"to {phase[k + 1]} at sample {k + 1}")
    if phase[0] != 1 or phase[-1] != 4:
        raise ParameterError(f"{source}: a jump must start in phase 1 (all feet) and end in phase 4 "
                             f"(landing), got {phase[0]} .. {phase[-1]}")
    obs = out["obstacles"]
    if obs.size and (np.any(obs[:, 1] <= obs[:, 0]) or np.any(obs[:, 3] <= obs[:, 2])):
        raise ParameterError(f"{source}: each obstacle row must be (xmin, xmax, zmin, zmax) with "
                             f"xmin < xmax and zmin < zmax, got {obs.tolist()}")
    _check_torques(out["tau"], out["qd"], params, source)
    _check_joint_ranges(out["q"], params, source)
    return JumpReference(
        t_s=out["t"], q=out["q"], qd=out["qd"], tau_nm=out["tau"], grf_n=out["grf"], phase=phase,
        points_m=out["points"], obstacles_m=obs, source=source,
    )


def _check_torques(tau: np.ndarray, qd: np.ndarray, params: RobotParams, source: str) -> None:
    """Lumped torques within twice one leg's limits at the trajectory's joint speeds."""
    for col, name in enumerate(LUMPED_JOINTS):
        joint = name.split("_")[1]
        speed = qd[:, 3 + col]
        lo, hi = params.torque_limits_at_speed(joint, speed)
        lo, hi = 2.0 * lo, 2.0 * hi
        slack = TORQUE_TOLERANCE * 2.0 * params.torque_max(joint)
        over = (tau[:, col] > hi + slack) | (tau[:, col] < lo - slack)
        if over.any():
            k = int(np.flatnonzero(over)[0])
            raise ParameterError(
                f"{source}: torque {name} = {tau[k, col]:.2f} N m at sample {k} is beyond the lumped limit "
                f"[{lo[k]:.2f}, {hi[k]:.2f}] N m at {speed[k]:.1f} rad/s (twice one leg's "
                f"{params.torque_max(joint):g} N m, with the torque-speed curve)")


def _check_joint_ranges(q: np.ndarray, params: RobotParams, source: str) -> None:
    for col, name in enumerate(LUMPED_JOINTS):
        lo, hi = params.limits.range(name.split("_")[1])
        v = q[:, 3 + col]
        out = (v < lo - 1e-6) | (v > hi + 1e-6)
        if out.any():
            k = int(np.flatnonzero(out)[0])
            raise ParameterError(f"{source}: joint {name} = {v[k]:.3f} rad at sample {k} is outside its "
                                 f"range [{lo:g}, {hi:g}] rad")
