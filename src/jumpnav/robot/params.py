"""Mini Cheetah parameters: frozen dataclasses loaded from one TOML file.

The file ``robot/data/mini_cheetah.toml`` is the single source of truth; every model in
jumpnav (the planar 7-DOF model, the planar MuJoCo twin and the 3D MuJoCo robot) is built
from a :class:`RobotParams` made from it. Reference: MIT Cheetah-Software,
``common/include/Dynamics/MiniCheetah.h`` (numbers only).

Frames: body x forward, y left, z up. Leg values describe a left leg; right legs mirror y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from jumpnav.errors import ParameterError

try:  # Python 3.11+
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

LEGS = ("FL", "FR", "RL", "RR")
"""Leg names in the order used everywhere a per-leg array appears."""
JOINTS = ("abad", "hip", "knee")
"""Joint names of one leg, proximal to distal."""
GRAVITY_M_S2 = 9.81


def leg_signs(leg: str) -> tuple[float, float]:
    """(front/rear sign along x, left/right sign along y) of a leg name."""
    if leg not in LEGS:
        raise ParameterError(f"unknown leg {leg!r}; legs are {', '.join(LEGS)}")
    return (1.0 if leg[0] == "F" else -1.0, 1.0 if leg[1] == "L" else -1.0)


def inertia_matrix(six: tuple[float, ...]) -> np.ndarray:
    """3x3 inertia from [ixx, iyy, izz, ixy, ixz, iyz]."""
    ixx, iyy, izz, ixy, ixz, iyz = six
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def physical_inertia(six: tuple[float, ...]) -> tuple[float, ...]:
    """The published inertia made physically consistent (triangle inequality of the
    principal moments, A + B >= C), by raising the smallest principal moment just enough.

    Cheetah-Software's hip link inertia violates it by about 1e-4 kg m^2 (MuJoCo refuses
    such a body). Every model in jumpnav uses this corrected tensor, so they stay consistent.
    Inertias that already satisfy it are returned unchanged.
    """
    w, v = np.linalg.eigh(inertia_matrix(six))
    deficit = w[2] - w[0] - w[1]
    if deficit <= 0:
        return tuple(float(x) for x in six)
    w = w.copy()
    w[0] += deficit * (1 + 1e-6)
    m = v @ np.diag(w) @ v.T
    return (m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2])


def mirror_inertia_y(six: tuple[float, ...]) -> tuple[float, ...]:
    """Inertia of the part mirrored through the xz plane (y -> -y)."""
    ixx, iyy, izz, ixy, ixz, iyz = six
    return (ixx, iyy, izz, -ixy, ixz, -iyz)


@dataclass(frozen=True)
class Link:
    """One rigid link of a leg (left-leg frame).

    Attributes:
        length_m: joint-to-next-joint (or to the foot contact) length [m].
        mass_kg: mass [kg].
        com_m: centre of mass in the link frame [m].
        inertia_kgm2: [ixx, iyy, izz, ixy, ixz, iyz] about the COM [kg m^2].
    """

    length_m: float
    mass_kg: float
    com_m: tuple[float, float, float]
    inertia_kgm2: tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class Body:
    """The trunk: mass [kg], inertia about its COM [kg m^2], collision box size [m]."""

    mass_kg: float
    inertia_kgm2: tuple[float, float, float, float, float, float]
    size_m: tuple[float, float, float]


@dataclass(frozen=True)
class LegGeometry:
    """Joint and rotor locations of the front-left leg [m]; foot ball radius [m]."""

    abad_location_m: tuple[float, float, float]
    abad_rotor_location_m: tuple[float, float, float]
    hip_location_m: tuple[float, float, float]
    hip_rotor_location_m: tuple[float, float, float]
    knee_rotor_location_m: tuple[float, float, float]
    foot_radius_m: float
    abad: Link
    hip: Link
    knee: Link

    @property
    def foot_centre_m(self) -> float:
        """Knee axis to the foot ball's centre [m]: the knee link's length reaches the foot's
        contact point (MIT's kinematics), the ball's centre sits one radius above it."""
        return self.knee.length_m - self.foot_radius_m


@dataclass(frozen=True)
class Rotor:
    """Motor rotor: mass [kg], inertia about / across the spin axis [kg m^2], gear ratios [-]."""

    mass_kg: float
    inertia_spin_kgm2: float
    inertia_cross_kgm2: float
    gear_ratio_abad: float
    gear_ratio_hip: float
    gear_ratio_knee: float

    def gear_ratio(self, joint: str) -> float:
        """Gear ratio of joint 'abad', 'hip' or 'knee'."""
        if joint not in JOINTS:
            raise ParameterError(f"unknown joint {joint!r}; joints are {', '.join(JOINTS)}")
        return getattr(self, f"gear_ratio_{joint}")

    def reflected_inertia(self, joint: str) -> float:
        """Rotor inertia seen at the joint, I_spin * N^2 [kg m^2] (MuJoCo's armature)."""
        return self.inertia_spin_kgm2 * self.gear_ratio(joint) ** 2


@dataclass(frozen=True)
class Actuator:
    """Motor constants [N m, N m/A, ohm, V] and joint friction [N m s/rad, N m]."""

    motor_torque_max_nm: float
    motor_kt_nm_per_a: float
    motor_resistance_ohm: float
    battery_voltage_v: float
    joint_damping_nms_per_rad: float
    joint_dry_friction_nm: float


@dataclass(frozen=True)
class Limits:
    """Joint ranges [rad] and speed limits [rad/s] of one leg."""

    abad_range_rad: tuple[float, float]
    hip_range_rad: tuple[float, float]
    knee_range_rad: tuple[float, float]
    abad_speed_max_rad_s: float
    hip_speed_max_rad_s: float
    knee_speed_max_rad_s: float

    def range(self, joint: str) -> tuple[float, float]:
        """Angle range [rad] of a joint."""
        return getattr(self, f"{joint}_range_rad")

    def speed_max(self, joint: str) -> float:
        """Speed limit [rad/s] of a joint."""
        return getattr(self, f"{joint}_speed_max_rad_s")


@dataclass(frozen=True)
class Stance:
    """Standing joint angles [rad] in Cheetah-Software's convention (abad 0)."""

    hip_rad: float
    knee_rad: float


@dataclass(frozen=True)
class Payload:
    """A box on top of the body: mass [kg], size [m], (x, y) of its centre on the top face [m]."""

    mass_kg: float
    size_m: tuple[float, float, float]
    offset_m: tuple[float, float]

    @property
    def present(self) -> bool:
        return self.mass_kg > 0.0


@dataclass(frozen=True)
class RobotParams:
    """All Mini Cheetah parameters. Build with :func:`load_params`; never mutate."""

    body: Body
    leg: LegGeometry
    rotor: Rotor
    actuator: Actuator
    limits: Limits
    stance: Stance
    payload: Payload
    source: str = field(default="", compare=False)

    # ---- derived quantities -------------------------------------------------------
    def torque_max(self, joint: str) -> float:
        """Joint torque limit [N m]: motor limit times gear ratio (18 / 18 / 28)."""
        return self.actuator.motor_torque_max_nm * self.rotor.gear_ratio(joint)

    def torque_speed_line(self, joint: str) -> tuple[float, float]:
        """(k [N m/V], c [V s/rad]) of the joint's torque-speed curve: the motoring torque is
        at most k (V - c qd) and the braking torque at least k (-V - c qd), V the battery voltage.

        Cheetah-Software's actuator model: the drive voltage needed for a torque is
        R i + back-EMF, with i = tau_motor / (1.5 K_T) and back-EMF = 2 K_T N qd; it cannot
        exceed the battery voltage. Every torque-speed limit in jumpnav (the simulated motors,
        the jump NLP, the checks) is this line, clipped to :meth:`torque_max`.
        """
        a = self.actuator
        n = self.rotor.gear_ratio(joint)
        return n * 1.5 * a.motor_kt_nm_per_a / a.motor_resistance_ohm, 2.0 * a.motor_kt_nm_per_a * n

    def torque_limits_at_speed(self, joint: str, speed_rad_s):
        """Available joint torque range (lo, hi) [N m] at a joint speed [rad/s]
        (:meth:`torque_speed_line` clipped to the torque limit; the motoring torque falls
        linearly from the limit to zero as the speed rises). Works on scalars and numpy arrays.
        """
        k, c = self.torque_speed_line(joint)
        v = self.actuator.battery_voltage_v
        tau_max = self.torque_max(joint)
        bemf = c * np.asarray(speed_rad_s, dtype=float)
        hi = np.clip(k * (v - bemf), -tau_max, tau_max)
        lo = np.clip(k * (-v - bemf), -tau_max, tau_max)
        return lo, hi

    def speed_at_zero_torque(self, joint: str) -> float:
        """Joint speed [rad/s] where the motoring torque reaches zero."""
        return self.actuator.battery_voltage_v / self.torque_speed_line(joint)[1]

    def speed_at_full_torque(self, joint: str) -> float:
        """Highest joint speed [rad/s] at which the full torque is still available."""
        k, c = self.torque_speed_line(joint)
        return (self.actuator.battery_voltage_v - self.torque_max(joint) / k) / c

    @property
    def leg_mass_kg(self) -> float:
        """Links of one leg [kg] (rotors excluded)."""
        return self.leg.abad.mass_kg + self.leg.hip.mass_kg + self.leg.knee.mass_kg

    @property
    def total_mass_kg(self) -> float:
        """Body + 4 legs + 12 rotors + payload [kg] (8.912 kg without payload)."""
        return (
            self.body.mass_kg
            + 4 * self.leg_mass_kg
            + 12 * self.rotor.mass_kg
            + self.payload.mass_kg
        )

    @property
    def leg_length_m(self) -> float:
        return self.leg.hip.length_m + self.leg.knee.length_m

    def standing_height_m(self) -> float:
        """Body-frame origin height [m] above the floor in the standing pose (level body)."""
        q1, q2 = self.stance.hip_rad, self.stance.knee_rad
        l1, l2 = self.leg.hip.length_m, self.leg.foot_centre_m
        foot_z = -(l1 * math.cos(q1) + l2 * math.cos(q1 + q2))
        return -foot_z + self.leg.foot_radius_m - self.leg.hip_location_m[2] - self.leg.abad_location_m[2]

    def payload_center_m(self) -> tuple[float, float, float]:
        """Payload box centre in the body frame [m]."""
        p = self.payload
        return (p.offset_m[0], p.offset_m[1], self.body.size_m[2] / 2 + p.size_m[2] / 2)

    def with_payload(self, mass_kg: float, size_m=None, offset_m=None) -> "RobotParams":
        """A copy carrying a payload of ``mass_kg`` (size and offset default to the file's)."""
        payload = Payload(
            mass_kg=float(mass_kg),
            size_m=tuple(size_m) if size_m is not None else self.payload.size_m,
            offset_m=tuple(offset_m) if offset_m is not None else self.payload.offset_m,
        )
        _validate_payload(payload, self.source or "with_payload()")
        new = replace(self, payload=payload)
        max_kg = max_payload_kg(new)
        if payload.mass_kg > max_kg:
            raise ParameterError(
                f"payload {payload.mass_kg:g} kg is more than the robot can stand with "
                f"(at most {max_kg:.1f} kg at the standing pose with the knee torque limit)"
            )
        return new


def max_payload_kg(params: RobotParams) -> float:
    """Largest payload [kg] the four knees can hold at the standing pose (static estimate).

    Each foot carries a quarter of the weight; the knee torque is the foot force times the
    horizontal distance from the knee to the foot. A payload that needs more than the knee
    torque limit cannot be stood with.
    """
    q1, q2 = params.stance.hip_rad, params.stance.knee_rad
    l2 = params.leg.foot_centre_m
    lever = abs(l2 * math.sin(q1 + q2))
    tau = params.torque_max("knee")
    robot = params.total_mass_kg - params.payload.mass_kg
    return 4 * tau / (GRAVITY_M_S2 * lever) - robot


# ---- loading and validation -------------------------------------------------------

_SCHEMA: dict[str, type] = {
    "body": Body,
    "leg": LegGeometry,
    "rotor": Rotor,
    "actuator": Actuator,
    "limits": Limits,
    "stance": Stance,
    "payload": Payload,
}
_LINK_TABLES = ("abad", "hip", "knee")


MAX_PARAMS_BYTES = 1_000_000
"""Largest parameter file read [bytes]: the packaged one is a few kilobytes."""


def default_params_path() -> Path:
    """Path of the packaged Mini Cheetah parameter file."""
    return Path(str(resources.files("jumpnav.robot") / "data" / "mini_cheetah.toml"))


def load_params(path: str | Path | None = None) -> RobotParams:
    """Load and validate a parameter file (default: the packaged Mini Cheetah).

    Raises:
        ParameterError: naming the file and the field that is missing, unknown or invalid.
    """
    path = Path(path) if path is not None else default_params_path()
    if path.is_dir():
        raise ParameterError(f"{path}: parameter file is a directory")
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_PARAMS_BYTES + 1)
    except FileNotFoundError:
        raise ParameterError(f"{path}: parameter file not found") from None
    except OSError as e:
        raise ParameterError(f"{path}: cannot read parameter file: {e.strerror or e}") from None
    if len(data) > MAX_PARAMS_BYTES:
        raise ParameterError(f"{path}: parameter file larger than {MAX_PARAMS_BYTES} bytes")
    try:
        raw = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise ParameterError(f"{path}: parameter file is not UTF-8 text (byte {e.start}); "
                             "is it a binary file?") from None
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"{path}: not valid TOML: {e}") from None
    return params_from_dict(raw, source=str(path))


def params_from_dict(raw: Mapping[str, Any], source: str = "<dict>") -> RobotParams:
    """Build :class:`RobotParams` from a nested mapping with the file's layout."""
    _check_keys(raw, set(_SCHEMA), "", source)
    parts = {}
    for name, cls in _SCHEMA.items():
        table = raw[name]
        if not isinstance(table, Mapping):
            raise ParameterError(f"{source}: [{name}] must be a table")
        if cls is LegGeometry:
            links = {}
            for lname in _LINK_TABLES:
                if lname not in table or not isinstance(table[lname], Mapping):
                    raise ParameterError(f"{source}: missing table [leg.{lname}]")
                links[lname] = _build(Link, table[lname], f"leg.{lname}", source)
            scalars = {k: v for k, v in table.items() if k not in _LINK_TABLES}
            parts[name] = _build(LegGeometry, scalars, name, source, extra=links)
        else:
            parts[name] = _build(cls, table, name, source)
    params = RobotParams(**parts, source=source)
    _validate(params, source)
    return params


def _check_keys(table: Mapping, expected: set[str], where: str, source: str) -> None:
    missing = sorted(expected - set(table))
    unknown = sorted(set(table) - expected)
    prefix = f"[{where}] " if where else ""
    if missing:
        raise ParameterError(f"{source}: {prefix}missing key(s): {', '.join(missing)}")
    if unknown:
        raise ParameterError(
            f"{source}: {prefix}unknown key(s): {', '.join(unknown)}; "
            f"expected: {', '.join(sorted(expected))}"
        )


def _build(cls, table: Mapping, where: str, source: str, extra: dict | None = None):
    extra = extra or {}
    names = [f.name for f in fields(cls) if f.name not in extra]
    _check_keys(table, set(names), where, source)
    values = {}
    for f in fields(cls):
        if f.name in extra:
            values[f.name] = extra[f.name]
            continue
        v = table[f.name]
        key = f"{where}.{f.name}"
        if isinstance(v, list):
            if not all(_is_number(x) for x in v):
                raise ParameterError(f"{source}: {key} must be a list of numbers, got {v!r}")
            v = tuple(float(x) for x in v)
            if not all(math.isfinite(x) for x in v):
                raise ParameterError(f"{source}: {key} must be finite, got {v!r}")
        elif _is_number(v):
            v = float(v)
            if not math.isfinite(v):
                raise ParameterError(f"{source}: {key} must be finite, got {v!r}")
        else:
            raise ParameterError(f"{source}: {key} must be a number or a list of numbers, got {v!r}")
        values[f.name] = v
    return cls(**values)


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _require(cond: bool, source: str, key: str, msg: str) -> None:
    if not cond:
        raise ParameterError(f"{source}: {key} {msg}")


def _validate_len(v, n, source, key):
    _require(isinstance(v, tuple) and len(v) == n, source, key, f"must have {n} numbers, got {v!r}")


def _validate_payload(p: Payload, source: str) -> None:
    _require(math.isfinite(p.mass_kg) and p.mass_kg >= 0, source, "payload.mass_kg",
             f"must be a finite mass >= 0 kg, got {p.mass_kg!r}")
    _validate_len(p.size_m, 3, source, "payload.size_m")
    _validate_len(p.offset_m, 2, source, "payload.offset_m")
    _require(all(s > 0 for s in p.size_m), source, "payload.size_m", f"must be positive, got {p.size_m!r}")


def _validate(p: RobotParams, source: str) -> None:
    b = p.body
    _require(b.mass_kg > 0, source, "body.mass_kg", f"must be positive, got {b.mass_kg!r}")
    _validate_len(b.inertia_kgm2, 6, source, "body.inertia_kgm2")
    _validate_len(b.size_m, 3, source, "body.size_m")
    _require(all(s > 0 for s in b.size_m), source, "body.size_m", f"must be positive, got {b.size_m!r}")
    _require_inertia(b.inertia_kgm2, source, "body.inertia_kgm2")
    g = p.leg
    for key in ("abad_location_m", "abad_rotor_location_m", "hip_location_m",
                "hip_rotor_location_m", "knee_rotor_location_m"):
        _validate_len(getattr(g, key), 3, source, f"leg.{key}")
    _require(g.foot_radius_m > 0, source, "leg.foot_radius_m", f"must be positive, got {g.foot_radius_m!r}")
    for name in _LINK_TABLES:
        link: Link = getattr(g, name)
        _require(link.length_m > 0, source, f"leg.{name}.length_m", f"must be positive, got {link.length_m!r}")
        _require(link.mass_kg > 0, source, f"leg.{name}.mass_kg", f"must be positive, got {link.mass_kg!r}")
        _validate_len(link.com_m, 3, source, f"leg.{name}.com_m")
        _validate_len(link.inertia_kgm2, 6, source, f"leg.{name}.inertia_kgm2")
        _require_inertia(link.inertia_kgm2, source, f"leg.{name}.inertia_kgm2")
    r = p.rotor
    for f in fields(Rotor):
        v = getattr(r, f.name)
        _require(v > 0, source, f"rotor.{f.name}", f"must be positive, got {v!r}")
    for f in fields(Actuator):
        v = getattr(p.actuator, f.name)
        ok = v >= 0 if f.name.startswith("joint_") else v > 0
        _require(ok, source, f"actuator.{f.name}", f"must be {'>= 0' if f.name.startswith('joint_') else 'positive'}, got {v!r}")
    for j in JOINTS:
        lo_hi = p.limits.range(j)
        _validate_len(lo_hi, 2, source, f"limits.{j}_range_rad")
        _require(lo_hi[0] < lo_hi[1], source, f"limits.{j}_range_rad", f"must be [low, high] with low < high, got {lo_hi!r}")
        _require(p.limits.speed_max(j) > 0, source, f"limits.{j}_speed_max_rad_s", "must be positive")
    for j, v in (("hip", p.stance.hip_rad), ("knee", p.stance.knee_rad)):
        lo, hi = p.limits.range(j)
        _require(lo <= v <= hi, source, f"stance.{j}_rad", f"must lie in limits.{j}_range_rad {lo, hi}, got {v!r}")
    _validate_payload(p.payload, source)


def _require_inertia(six, source, key):
    eig = np.linalg.eigvalsh(inertia_matrix(six))
    _require(bool(np.all(eig > 0)), source, key, f"must be positive definite, got {six!r}")
