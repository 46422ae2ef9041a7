"""The reference a jump controller plays: an optimized planar trajectory, read and validated
against the robot it is played on.

A trajectory directory (written by ``jumpnav jump optimize``) holds ``trajectory.npz``, its
arrays as described in :mod:`jumpnav.jump.trajectory`.

:func:`load_reference` refuses a file before anything moves (a :class:`ParameterError` naming
the array and what was expected) when an array is missing or has the wrong shape, holds NaN
or infinity, when time does not increase, when phases are out of order, or when a torque is
beyond the lumped limits (twice one leg's, including the torque-speed curve at the
trajectory's own joint speeds). It returns a :class:`jumpnav.jump.trajectory.Trajectory`
(its ``source`` the file read); the controller resamples it at the control rate with
:meth:`Trajectory.resample`.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.jump.trajectory import Trajectory
from jumpnav.robot.params import RobotParams

TRAJECTORY_FILE = "trajectory.npz"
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


def trajectory_path(path: str | Path) -> Path:
    """The trajectory file of a directory (or the file itself)."""
    p = Path(path)
    return p / TRAJECTORY_FILE if p.is_dir() else p


def load_reference(path: str | Path, params: RobotParams) -> Trajectory:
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


def validate_arrays(arrays: dict, params: RobotParams, source: str = "<arrays>") -> Trajectory:
    """Check a dict of trajectory arrays and build a :class:`Trajectory` (float arrays, integer
    phases, ``source`` set)."""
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
    return Trajectory(
        t=out["t"], q=out["q"], qd=out["qd"], tau=out["tau"], grf=out["grf"], phase=phase,
        points=out["points"], obstacles=obs, source=source,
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
