"""The optimized jump as data: the :class:`Trajectory` dataclass and its file formats.

Files written for one jump (see docs/jump_optimization.md):

- ``trajectory.npz``: arrays ``t`` (N), ``q`` (N x 7, the planar model's order), ``qd`` (N x 7),
  ``tau`` (N x 4: front hip, front knee, back hip, back knee; lumped, i.e. twice one leg's),
  ``grf`` (N x 4: front x, front z, back x, back z), ``phase`` (N, 1-4), ``points``
  (N x 6 x 2: world x, z of front hip, knee, foot, back hip, knee, foot) and ``obstacles``
  (K x 4: xmin, xmax, zmin, zmax). ``t`` is strictly increasing; at a phase boundary the
  node of the new phase is kept (its forces are those of the new contact set).
- ``jump.dat``: MIT Cheetah-Software's ``DataReader`` format: raw little-endian float32, 22
  values per 1 ms sample: q (7), qd (7), tau (4), forces (4). The joint convention of the
  planar model *is* Cheetah-Software's (:mod:`jumpnav.robot.leg`: hip and knee about -y, knees
  behind the hips, q_hip ~ -0.8, q_knee ~ 1.6 standing; pitch positive nose down), so the values
  are written as they are, sampled by linear interpolation.
- ``jump.csv``: the same 1 ms samples with named columns (plus ``t`` and ``phase``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from jumpnav.errors import ParameterError
from jumpnav.jump.phases import FEET, PHASES
from jumpnav.robot.planar import GRF_NAMES, NQ, NU, Q_NAMES, U_NAMES

DAT_COLUMNS = (
    tuple(f"q_{n}" for n in Q_NAMES)
    + tuple(f"qd_{n}" for n in Q_NAMES)
    + tuple(f"tau_{n}" for n in U_NAMES)
    + tuple(f"grf_{n}" for n in GRF_NAMES)
)
"""The 22 columns of one ``jump.dat`` sample, in order."""
DAT_VALUES_PER_SAMPLE = 22
DAT_SAMPLE_S = 0.001


@dataclass(frozen=True)
class Trajectory:
    """A planar jump sampled at the collocation nodes, or on a uniform grid (:meth:`resample`).

    The one trajectory type of jumpnav: the optimizer returns it, :func:`load_npz` reads it,
    :func:`jumpnav.control.jump_reference.load_reference` validates it against a robot's limits
    and the jump controller plays it.

    Attributes:
        t: times [s], shape (N,), strictly increasing (0 at the start of an optimized jump or of
            a resampled one; a file read from elsewhere may start anywhere).
        q: planar coordinates [m, m, rad, rad x 4], (N, 7).
        qd: their rates, (N, 7).
        tau: lumped joint torques [N m], (N, 4).
        grf: ground forces on the front and back foot [N], (N, 4).
        phase: 1 all feet, 2 rear feet, 3 flight, 4 landing; (N,) ints.
        points: key points (world x, z) [m], (N, 6, 2).
        obstacles: bar rectangles [xmin, xmax, zmin, zmax] [m], (K, 4).
        source: where it was read from (for messages; not part of equality).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    grf: np.ndarray
    phase: np.ndarray
    points: np.ndarray
    obstacles: np.ndarray
    source: str = field(default="", compare=False)

    def __post_init__(self):
        n = len(self.t)
        shapes = {"t": (n,), "q": (n, NQ), "qd": (n, NQ), "tau": (n, NU), "grf": (n, 4),
                  "phase": (n,), "points": (n, 6, 2)}
        for k, shape in shapes.items():
            a = np.asarray(getattr(self, k))
            if a.shape != shape:
                raise ParameterError(f"trajectory {k} must have shape {shape}, got {a.shape}")
            if not np.all(np.isfinite(a)):
                raise ParameterError(f"trajectory {k} has non-finite values")
        obs = np.asarray(self.obstacles)
        if obs.ndim != 2 or obs.shape[1] != 4:
            raise ParameterError(f"trajectory obstacles must have shape (K, 4), got {obs.shape}")
        if n < 2 or np.any(np.diff(self.t) <= 0):
            raise ParameterError("trajectory t must have >= 2 strictly increasing times")
        if not set(np.unique(self.phase).astype(int)) <= {1, 2, 3, 4}:
            raise ParameterError("trajectory phase values must be 1..4")

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def dt_s(self) -> float:
        """The sample step [s] of a uniformly sampled trajectory (one made by :meth:`resample`).

        Raises:
            ParameterError: the samples are not evenly spaced (e.g. collocation nodes).
        """
        steps = np.diff(self.t)
        if not np.allclose(steps, steps[0], rtol=1e-9, atol=1e-12):
            raise ParameterError(f"{self.source or 'trajectory'}: samples are not evenly spaced "
                                 f"(steps {steps.min():.6g} .. {steps.max():.6g} s); resample it first")
        return float(steps[0])

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(getattr(self, k)) for k in
                ("t", "q", "qd", "tau", "grf", "phase", "points", "obstacles")}

    # ---- phase timing -------------------------------------------------------------
    def phase_start_s(self, phase: int) -> float:
        """Time since the start of the trajectory at which ``phase`` begins [s].

        A phase boundary lies between the last sample of one phase and the first of the
        next; the first sample of the phase is taken as its start.
        """
        idx = np.flatnonzero(np.asarray(self.phase) == phase)
        if idx.size == 0:
            raise ParameterError(f"{self.source or 'trajectory'}: trajectory has no phase {phase} "
                                 f"({PHASES[phase - 1].name})")
        return float(self.t[idx[0]] - self.t[0])

    def phase_durations_s(self) -> dict[str, float]:
        """Duration of each phase [s], from phase start to the next phase's start."""
        starts = [self.phase_start_s(ph.number) for ph in PHASES] + [self.duration_s]
        return {ph.name: starts[i + 1] - starts[i] for i, ph in enumerate(PHASES)}

    # ---- sampling -------------------------------------------------------------
    def phase_at(self, times: np.ndarray) -> np.ndarray:
        """Phase of each time: that of the node at or before it."""
        return _phase_at(np.asarray(self.phase), self.t, times)

    def sample(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """Linear interpolation of q, qd, tau, grf at ``times`` (clamped to the ends), with the
        force of a foot that is not in contact in a sample's phase set to zero."""
        times = np.asarray(times, float)
        out = {"t": times, "phase": self.phase_at(times)}
        for k in ("q", "qd", "tau", "grf"):
            out[k] = _interp_columns(times, self.t, np.asarray(getattr(self, k)))
        # a foot that is not in contact in a sample's phase carries no force (the interpolation
        # towards a touchdown node would otherwise ramp the landing force up during the flight)
        for ph in PHASES:
            m = out["phase"] == ph.number
            for fi, foot in enumerate(FEET):
                if not ph.in_contact(foot):
                    out["grf"][m, 2 * fi:2 * fi + 2] = 0.0
        return out

    def sample_1ms(self) -> dict[str, np.ndarray]:
        """Samples every 1 ms from t[0] to t[-1] (the DataReader rate)."""
        n = int(np.floor(self.duration_s / DAT_SAMPLE_S + 1e-9)) + 1
        return self.sample(self.t[0] + DAT_SAMPLE_S * np.arange(n))

    def resample(self, dt_s: float) -> Trajectory:
        """The trajectory on a uniform grid of step ``dt_s`` [s] from 0 (its start) to its end.

        Paper section VI-A: "the reference joint trajectory and torque input are then linearly
        interpolated with a 1 kHz sample rate". Every array (q, qd, tau, grf, points) is
        interpolated linearly as it is, ground forces included: the jump controller reads the
        planned stance forces of phases 1-2 from it (the abad feed-forward), and a plan's
        swing-foot forces are zero at its nodes. (:meth:`sample` also zeroes the force of a
        foot out of contact between nodes, for the exported files.) A grid point takes the
        phase of the interval it lies in, so a phase starts on the grid up to one step after
        its node (the planned phase times are those of the nodes); the obstacles and the source
        are carried along.
        """
        if not (np.isfinite(dt_s) and dt_s > 0):
            raise ParameterError(f"resampling step must be a positive time in s, got {dt_s!r}")
        t = self.t - self.t[0]
        n = int(np.floor(t[-1] / dt_s + 1e-9)) + 1
        grid = np.arange(n) * dt_s
        points = np.asarray(self.points)
        return Trajectory(
            t=grid,
            q=_interp_columns(grid, t, np.asarray(self.q)),
            qd=_interp_columns(grid, t, np.asarray(self.qd)),
            tau=_interp_columns(grid, t, np.asarray(self.tau)),
            grf=_interp_columns(grid, t, np.asarray(self.grf)),
            phase=_phase_at(np.asarray(self.phase), t, grid),
            points=_interp_columns(grid, t, points.reshape(len(t), -1)).reshape(n, *points.shape[1:]),
            obstacles=np.array(self.obstacles),
            source=self.source,
        )


def _interp_columns(times: np.ndarray, t_nodes: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Each column of the (N, m) node values ``a`` linearly interpolated at ``times``."""
    return np.stack([np.interp(times, t_nodes, a[:, j]) for j in range(a.shape[1])], axis=1)


def _phase_at(phase: np.ndarray, t_nodes: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Phase of each time: that of the node at or before it (clamped to the ends)."""
    idx = np.searchsorted(t_nodes, times, side="right") - 1
    return phase[np.clip(idx, 0, len(t_nodes) - 1)].astype(int)


# ---- npz -----------------------------------------------------------------------
def save_npz(traj: Trajectory, path: str | Path) -> Path:
    path = Path(path)
    np.savez(path, **traj.arrays())
    return path


def load_npz(path: str | Path) -> Trajectory:
    with np.load(Path(path)) as f:
        missing = [k for k in ("t", "q", "qd", "tau", "grf", "phase", "points", "obstacles") if k not in f]
        if missing:
            raise ParameterError(f"{path}: not a jump trajectory, missing arrays {missing}")
        return Trajectory(**{k: np.array(f[k]) for k in
                             ("t", "q", "qd", "tau", "grf", "phase", "points", "obstacles")})


# ---- MIT DataReader .dat ----------------------------------------------------------
def dat_matrix(traj: Trajectory) -> np.ndarray:
    """The 1 ms samples as an (M, 22) float64 matrix in the DataReader column order."""
    s = traj.sample_1ms()
    return np.hstack([s["q"], s["qd"], s["tau"], s["grf"]])


def write_dat(traj: Trajectory, path: str | Path) -> Path:
    """Write ``jump.dat``: raw little-endian float32, 22 values per 1 ms sample."""
    path = Path(path)
    dat_matrix(traj).astype("<f4").tofile(path)
    return path


def read_dat(path: str | Path) -> np.ndarray:
    """Read a DataReader file back as an (M, 22) float32 array."""
    raw = np.fromfile(Path(path), dtype="<f4")
    if raw.size == 0 or raw.size % DAT_VALUES_PER_SAMPLE:
        raise ParameterError(
            f"{path}: {raw.size} float32 values is not a whole number of {DAT_VALUES_PER_SAMPLE}-value samples")
    return raw.reshape(-1, DAT_VALUES_PER_SAMPLE)


def write_csv(traj: Trajectory, path: str | Path) -> Path:
    """Write ``jump.csv``: t, phase and the 22 DataReader columns, one row per 1 ms."""
    path = Path(path)
    s = traj.sample_1ms()
    m = np.hstack([s["t"][:, None], s["phase"][:, None], dat_matrix(traj)])
    header = ",".join(("t", "phase") + DAT_COLUMNS)
    fmt = ["%.4f", "%d"] + ["%.7g"] * DAT_VALUES_PER_SAMPLE
    np.savetxt(path, m, delimiter=",", header=header, comments="", fmt=fmt)
    return path


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read ``jump.csv`` back as a dict of named columns."""
    m = np.genfromtxt(Path(path), delimiter=",", names=True)
    return {name: np.asarray(m[name]) for name in m.dtype.names}
