"""The walking controller: convex-MPC trot, balance stand, stand-up and transitions.

:class:`WalkingController` is stepped inside the caller's MuJoCo loop (1 kHz recommended,
500 Hz works): ``tau = ctrl.compute(data, t, VelocityCommand(vx, vy, yaw_rate))`` returns 12
joint torques (FL abad .. RR knee) already clamped by :class:`~jumpnav.sim.actuation.TorqueLimiter`
(clamping again is harmless). Body pose and twist are read from the simulator (``MjData``): no
state estimator yet.

Every ``MpcSettings.dt_s`` the convex MPC (:mod:`jumpnav.control.mpc`) plans ground reaction
forces over the horizon; stance legs apply tau = J^T R^T (-f) plus Cartesian and joint damping,
swing legs follow Raibert footholds with a Cartesian PD (:mod:`jumpnav.control.swing`).

Modes:
    "standup" - joint-space stand-up from lying (entered by :meth:`reset` when the trunk is low).
    "stand"   - balance stand: all four feet down, the MPC holds the body position, height and
                yaw; an optional target yaw is reached first by trotting in place.
    "walk"    - trot tracking the (rate-limited) velocity command.
Stand -> walk starts the trot at the next MPC step; walk -> stand ramps the command to zero and
puts the swinging pair down at the end of its swing before all four feet stay down.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import mujoco
import numpy as np

from jumpnav.control.fall import FallCriteria, fall_reason
from jumpnav.control.gait import Gait, standing, trot
from jumpnav.robot.leg import FourLegs, all_legs, foot_jacobian, inverse_kinematics
from jumpnav.control.mpc import ConvexMpc, MpcSettings, reference_trajectory
from jumpnav.control.srb_model import SrbDynamics, rigid_body, rz
from jumpnav.control.swing import SwingSettings, raibert_footholds, swing_points
from jumpnav.errors import ParameterError, SolveError
from jumpnav.rotations import rpy_from_rotation, wrap_angle
from jumpnav.validation import require_positive
from jumpnav.robot.params import RobotParams
from jumpnav.sim.actuation import TorqueLimiter
from jumpnav.sim.indexing import JUMPNAV_NAMING, RobotIndex, RobotNaming

MODES = ("stand", "walk")


CATCH_GAIN_PER_S = 4.0
"""After :meth:`WalkingController.catch` with a target: reference speed per metre to go [1/s]..."""
CATCH_SPEED_M_S = 0.3
"""...capped at this speed [m/s]."""


class CommandClippedWarning(UserWarning):
    """A velocity command was beyond the walking limits and was clipped."""


@dataclass(frozen=True)
class VelocityCommand:
    """Planar velocity command in the heading (yaw) frame: vx forward, vy left [m/s], yaw rate [rad/s]."""

    vx: float = 0.0
    vy: float = 0.0
    yaw_rate: float = 0.0

    def __post_init__(self):
        for name in ("vx", "vy", "yaw_rate"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
                raise ParameterError(f"VelocityCommand.{name} must be a finite number, got {v!r}")

    def as_array(self) -> np.ndarray:
        return np.array([self.vx, self.vy, self.yaw_rate], dtype=float)


_ZERO_COMMAND = VelocityCommand()


@dataclass(frozen=True)
class CommandLimits:
    """Largest commands the walking controller accepts [m/s, rad/s]; beyond them it clips and warns."""

    vx_forward_m_s: float = 2.0
    vx_backward_m_s: float = 0.8
    vy_m_s: float = 0.5
    yaw_rate_rad_s: float = 2.0

    def clip(self, cmd: VelocityCommand) -> tuple[VelocityCommand, list[str]]:
        """The command within the limits and a message per clipped component."""
        out, msgs = [], []
        for name, v, lo, hi in (("vx", cmd.vx, -self.vx_backward_m_s, self.vx_forward_m_s),
                                ("vy", cmd.vy, -self.vy_m_s, self.vy_m_s),
                                ("yaw_rate", cmd.yaw_rate, -self.yaw_rate_rad_s, self.yaw_rate_rad_s)):
            c = min(max(float(v), lo), hi)
            if c != v:
                msgs.append(f"{name} {v:g} clipped to {c:g} (limits [{lo:g}, {hi:g}])")
            out.append(c)
        return VelocityCommand(*out), msgs


@dataclass(frozen=True)
class WalkingSettings:
    """Everything tunable in the walking controller (units in the names).

    Attributes:
        mpc, swing: settings of the MPC and the swing legs.
        gait_segments: trot cycle in MPC steps (10 x 30 ms = 0.3 s).
        accel_m_s2, yaw_accel_rad_s2: rate limits of the command filter.
        stance_kd: Cartesian damping of stance feet [N s/m]; joint_kd: joint damping [N m s/rad].
        leg_bias_compensation: add the legs' gravity and Coriolis torques (MuJoCo's qfrc_bias of
            the leg joints, i.e. the model built from the same RobotParams) to every leg, so that
            stance feet push with the MPC's force and swing feet are not dragged down.
        position_lead_max_m, yaw_lead_max_rad: how far the integrated reference may run ahead.
        standup_fold_s, standup_rise_s: stand-up phase durations [s]; standup_kp, standup_kd: joint PD.
        settle_speed_m_s, settle_rate_rad_s, settle_time_s: "standing still" thresholds.
        turn_gain, turn_tolerance_rad: turning in place to a commanded stop yaw.
        foothold_every_ticks: how often (control ticks) footholds are recomputed during a swing.
        trim_gain_per_s, trim_max: integral action on roll, pitch [rad] and height [m] errors,
            added to the MPC reference (limited to trim_max); walking only, reset on standing.
        fall: fall criteria.
    """

    mpc: MpcSettings = field(default_factory=MpcSettings)
    swing: SwingSettings = field(default_factory=SwingSettings)
    gait_segments: int = 10
    accel_m_s2: float = 2.0
    yaw_accel_rad_s2: float = 4.0
    stance_kd: float = 5.0
    joint_kd: float = 0.1
    leg_bias_compensation: bool = True
    foothold_every_ticks: int = 5
    trim_gain_per_s: float = 2.0
    trim_max: float = 0.04
    position_lead_max_m: float = 0.1
    yaw_lead_max_rad: float = 0.2
    standup_fold_s: float = 0.5
    standup_rise_s: float = 1.0
    standup_kp: float = 80.0
    standup_kd: float = 2.0
    settle_speed_m_s: float = 0.02
    settle_rate_rad_s: float = 0.05
    settle_time_s: float = 0.2
    turn_gain: float = 2.0
    turn_tolerance_rad: float = math.radians(1.0)
    limits: CommandLimits = field(default_factory=CommandLimits)
    fall: FallCriteria = field(default_factory=FallCriteria)

    def __post_init__(self):
        require_positive(self, ("accel_m_s2", "yaw_accel_rad_s2", "standup_fold_s", "standup_rise_s", "standup_kp",
                     "settle_time_s", "turn_gain", "turn_tolerance_rad", "position_lead_max_m", "yaw_lead_max_rad"))
        for name in ("stance_kd", "joint_kd", "standup_kd", "settle_speed_m_s", "settle_rate_rad_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ParameterError(f"WalkingSettings.{name} must be finite and >= 0, got {v!r}")


@dataclass
class BodyState:
    """State read from MjData: rotation, rpy, trunk origin, COM, velocities (world), joints."""

    R: np.ndarray
    rpy: np.ndarray
    p_origin: np.ndarray
    v_origin: np.ndarray
    omega_world: np.ndarray
    omega_body: np.ndarray
    p_com: np.ndarray
    v_com: np.ndarray
    q: np.ndarray   # (4, 3)
    qd: np.ndarray  # (4, 3)


@dataclass(frozen=True)
class _GaitTick:
    """Where the gait is at one control tick: its MPC step, whether this tick starts it, each
    leg's swing progress (0..1; negative in stance), the swinging legs, and the swing and stance
    durations of the gait [s] (swing 0 for the standing gait)."""

    step: int
    new_step: bool
    swing_phase: np.ndarray  # (4,)
    swinging: np.ndarray     # (4,) bool
    swing_s: float
    stance_s: float


@dataclass(frozen=True)
class _Feet:
    """The four feet now: positions in the body frame and in the world [m], velocities relative
    to the body, in the body frame [m/s] (rows FL FR RL RR)."""

    body: np.ndarray
    world: np.ndarray
    v_body: np.ndarray


def _cross_rows(w: np.ndarray, p: np.ndarray) -> np.ndarray:
    """w x p for one vector w and rows p (n, 3)."""
    w0, w1, w2 = w.tolist()
    return p @ np.array(((0.0, w2, -w1), (-w2, 0.0, w0), (w1, -w0, 0.0)))  # rows times skew(w)^T


class WalkingController:
    """Convex-MPC trot and balance stand for the Mini Cheetah in MuJoCo (see module docstring)."""

    def __init__(self, params: RobotParams, model: mujoco.MjModel, settings: WalkingSettings | None = None,
                 naming: RobotNaming = JUMPNAV_NAMING):
        self.params = params
        self.model = model
        self.s = settings or WalkingSettings()
        self.idx = RobotIndex.from_model(model, naming)
        self.limiter = TorqueLimiter(params)
        self.legs = all_legs(params)
        self.four = FourLegs(params)
        self._kp_swing = self.s.swing.kp()
        self.body = rigid_body(params)
        self.mpc = ConvexMpc(SrbDynamics(self.body), self.s.mpc)
        self.trot: Gait = trot(self.s.gait_segments)
        self.standing_gait: Gait = standing(self.s.gait_segments)
        self.com_height_m = params.standing_height_m() + float(self.body.com_offset_m[2])
        self.foot_z_m = params.leg.foot_radius_m
        st = params.stance
        self.q_stand = np.tile([0.0, st.hip_rad, st.knee_rad], (4, 1))
        self.shoulders_b = np.array([np.asarray(g.abad_m) + [0.0, g.abad_link_m, 0.0] for g in self.legs.values()])
        self.solve_times_s: list[float] = []
        self.build_times_s: list[float] = []
        self.solve_failures = 0
        self.last_qp = None
        self.last_solution = None
        self._mode = "stand"
        self._initialized = False
        self._last_cmd_in = None
        self._last_cmd = VelocityCommand()
        self._last_clip_msgs: list[str] = []

    # ---- public API -------------------------------------------------------------------
    @property
    def status(self) -> str:
        """What the controller is doing (:attr:`mode`)."""
        return self.mode

    @property
    def mode(self) -> str:
        """"standup", "stand" or "walk" (the mode in effect, which can lag a request)."""
        return self._mode

    @property
    def stance_feet(self) -> np.ndarray:
        """(4,) bool, FL FR RL RR: feet the current MPC step schedules in stance."""
        return self._contact

    @property
    def requested_mode(self) -> str:
        return self._requested

    def reset(self, data: mujoco.MjData, t: float = 0.0) -> None:
        """Take over the robot in its current state: stand (or stand up, if it is lying)."""
        x = self.read_state(data)
        self.mpc.reset()
        self._yaw_unwrapped = float(x.rpy[2])
        self._yaw_raw_prev = float(x.rpy[2])
        self._cmd_filt = np.zeros(3)
        self._p_des = x.p_com[:2].copy()
        self._yaw_des = self._yaw_unwrapped
        self._stop_yaw: float | None = None
        self._requested = "stand"
        self._gait = self.standing_gait
        self._gait_t0 = t
        self._mpc_step = -1
        self._forces = np.zeros((4, 3))
        self._contact = np.ones(4, dtype=bool)
        self._swing_p0 = np.zeros((4, 3))
        self._foothold = np.zeros((4, 3))
        self._was_swing = np.zeros(4, dtype=bool)
        self._still_since: float | None = None
        self._trim = np.zeros(3)
        self._foothold_ticks = 0
        self._t = t
        self.fall: str | None = None
        self._catch_target = False
        self.ground_z_m = 0.0
        """Height of the ground the robot stands on [m] (0: the floor; :meth:`catch` measures it)."""
        low = x.p_origin[2] < 0.75 * self.params.standing_height_m()
        if low:
            self._begin_standup(x, t)
        else:
            self._mode = "stand"
        self._initialized = True

    def catch(self, data: mujoco.MjData, t: float, target_xy: np.ndarray) -> None:
        """Take over a moving robot on its feet (a jump's touchdown): balance stand at once, however
        low the trunk is, on the ground under the lowest foot, with the position target
        ``target_xy`` (world x, y of the trunk origin, e.g. where the jump's plan ends), reached by
        a reference that moves from the body toward it."""
        target = np.asarray(target_xy, float)
        if target.shape != (2,) or not np.all(np.isfinite(target)):
            raise ParameterError(f"target_xy must be 2 finite numbers (world x, y), got {target_xy!r}")
        self.reset(data, t)
        x = self.read_state(data)
        self._mode = "stand"
        self._p_des = target + (x.p_com[:2] - x.p_origin[:2])
        self._catch_target = True
        # the ground under the first foot down (a landing need not be at the take-off's height)
        feet_b, _ = self.four.kinematics(x.q)
        self.ground_z_m = float(np.min(x.p_origin[2] + feet_b @ x.R.T[:, 2]) - self.foot_z_m)

    def run_on(self, speed_m_s: float) -> None:
        """Trot on at ``speed_m_s`` forward (heading frame) from now, the command filter starting
        at that speed rather than ramping up from rest: for a robot that arrives faster than a
        stand can brake (a jump's landing). Lower the speed with the ``cmd`` of
        :meth:`compute`, then :meth:`set_mode` ("stand")."""
        self._require_init()
        if not math.isfinite(speed_m_s):
            raise ParameterError(f"speed must be finite, got {speed_m_s!r}")
        self._requested = "walk"
        self._catch_target = False
        self._cmd_filt[:] = (speed_m_s, 0.0, 0.0)

    def set_mode(self, mode: str, yaw: float | None = None) -> None:
        """Request "stand" or "walk". ``yaw`` [rad, world] with "stand": turn in place to it first,
        then stand still there."""
        if mode not in MODES:
            raise ParameterError(f"unknown walking mode {mode!r}; modes are {', '.join(MODES)}")
        if yaw is not None:
            if mode != "stand":
                raise ParameterError("a target yaw is only accepted with mode 'stand'")
            if not math.isfinite(yaw):
                raise ParameterError(f"target yaw must be finite, got {yaw!r}")
        self._require_init()
        self._requested = mode
        if mode == "stand" and yaw is not None:
            # nearest equivalent of yaw to the current unwrapped yaw
            self._stop_yaw = self._yaw_unwrapped + wrap_angle(yaw - self._yaw_unwrapped)
        else:
            self._stop_yaw = None

    def position_error_m(self, data: mujoco.MjData) -> float:
        """Horizontal distance from the body's COM to the stand's position target [m]."""
        return float(np.linalg.norm(self._p_des - self.read_state(data).p_com[:2]))

    def standing_still(self) -> bool:
        """True when standing (all feet down) and the body has been still for settle_time_s."""
        return (self._mode == "stand" and self._still_since is not None
                and self._t - self._still_since >= self.s.settle_time_s)

    def compute(self, data: mujoco.MjData, t: float, cmd: VelocityCommand | None = None) -> np.ndarray:
        """12 joint torques [N m] for time t [s], clamped by the torque-speed limits."""
        self._require_init()
        if cmd is None:
            cmd = _ZERO_COMMAND
        elif not isinstance(cmd, VelocityCommand):
            raise ParameterError(f"cmd must be a VelocityCommand, got {type(cmd).__name__}")
        if not math.isfinite(t):
            raise ParameterError(f"time must be finite, got {t!r}")
        if cmd is not self._last_cmd_in:
            self._last_cmd_in = cmd
            clipped, msgs = self.s.limits.clip(cmd)
            if msgs and msgs != self._last_clip_msgs:
                warnings.warn("; ".join(msgs), CommandClippedWarning, stacklevel=2)
            self._last_clip_msgs = msgs
            self._last_cmd = clipped
        cmd = self._last_cmd
        dt = max(0.0, t - self._t)
        self._t = t
        x = self.read_state(data)
        self._update_yaw(x)
        if self.fall is None:
            self.fall = (fall_reason(float(x.p_origin[2] - self.ground_z_m), x.R, self.s.fall)
                         if self._mode != "standup" else None)
        if self._mode == "standup":
            tau = self._standup_torques(x, t)
        else:
            tau = self._locomotion_torques(x, t, dt, cmd)
            if self.s.leg_bias_compensation:
                tau = tau + data.qfrc_bias[self.idx.dof_adr]
        self._update_still(x, t)
        return self.limiter.clamp(tau, x.qd.ravel())

    # ---- state ------------------------------------------------------------------------
    def read_state(self, data: mujoco.MjData) -> BodyState:
        """Body pose and twist from the simulator (no estimator), joints by name."""
        i = self.idx
        R = data.xmat[i.trunk_body].reshape(3, 3).copy()
        a, b = i.root_qpos_adr, i.root_dof_adr
        p_o = data.qpos[a:a + 3].copy()
        v = data.qvel[b:b + 6]
        v_o, w_b = v[:3].copy(), v[3:].copy()
        w_w = R @ w_b
        c = R @ self.body.com_offset_m
        (w0, w1, w2), (c0, c1, c2) = w_w.tolist(), c.tolist()
        wc = np.array((w1 * c2 - w2 * c1, w2 * c0 - w0 * c2, w0 * c1 - w1 * c0))
        return BodyState(R=R, rpy=rpy_from_rotation(R), p_origin=p_o, v_origin=v_o, omega_world=w_w, omega_body=w_b,
                         p_com=p_o + c, v_com=v_o + wc, q=data.qpos[i.qpos_adr].reshape(4, 3),
                         qd=data.qvel[i.dof_adr].reshape(4, 3))

    def _update_yaw(self, x: BodyState) -> None:
        d = wrap_angle(float(x.rpy[2]) - self._yaw_raw_prev)
        self._yaw_raw_prev = float(x.rpy[2])
        self._yaw_unwrapped += d

    def _update_still(self, x: BodyState, t: float) -> None:
        still = (self._mode == "stand" and math.hypot(*x.v_com.tolist()) < self.s.settle_speed_m_s
                 and math.hypot(*x.omega_world.tolist()) < self.s.settle_rate_rad_s)
        if not still:
            self._still_since = None
        elif self._still_since is None:
            self._still_since = t

    def _require_init(self) -> None:
        if not self._initialized:
            raise ParameterError("WalkingController.reset(data) must be called before use")

    # ---- stand-up ---------------------------------------------------------------------
    def _begin_standup(self, x: BodyState, t: float) -> None:
        self._mode = "standup"
        self._standup_t0 = t
        self._standup_q0 = x.q.copy()
        fold_h = 0.13
        self._q_fold = np.array([inverse_kinematics(g, [0.0, g.abad_link_m, -fold_h]) for g in self.legs.values()])

    def _standup_torques(self, x: BodyState, t: float) -> np.ndarray:
        s = self.s
        el = t - self._standup_t0
        if el < s.standup_fold_s:
            a = 0.5 - 0.5 * math.cos(math.pi * el / s.standup_fold_s)
            q_des, ff = (1 - a) * self._standup_q0 + a * self._q_fold, 0.0
        elif el < s.standup_fold_s + s.standup_rise_s:
            a = (el - s.standup_fold_s) / s.standup_rise_s
            a = 0.5 - 0.5 * math.cos(math.pi * a)
            q_des, ff = (1 - a) * self._q_fold + a * self.q_stand, a
        else:
            self._enter_stand(x, t)
            return self._locomotion_torques(x, t, 0.0, VelocityCommand())
        tau = s.standup_kp * (q_des - x.q) - s.standup_kd * x.qd
        weight = np.array([0.0, 0.0, -self.body.mass_kg * 9.81 / 4 * ff])
        for i, g in enumerate(self.legs.values()):
            tau[i] += foot_jacobian(g, x.q[i]).T @ (x.R.T @ weight)
        return tau.ravel()

    # ---- locomotion -------------------------------------------------------------------
    def _enter_stand(self, x: BodyState, t: float) -> None:
        self._mode = "stand"
        self._trim[:] = 0.0  # the walking trims would tilt the standing body, then unwind slowly
        self._gait = self.standing_gait
        self._p_des = x.p_com[:2].copy()
        self._yaw_des = self._yaw_unwrapped if self._stop_yaw is None else self._stop_yaw
        self._cmd_filt[:] = 0.0
        self._gait_t0 = t
        self._mpc_step = -1

    def _enter_walk(self, x: BodyState, t: float) -> None:
        self._mode = "walk"
        self._gait = self.trot
        self._gait_t0 = t
        self._mpc_step = -1
        self._p_des = x.p_com[:2].copy()
        self._yaw_des = self._yaw_unwrapped

    def _filter_command(self, target: np.ndarray, dt: float) -> None:
        lim = np.array([self.s.accel_m_s2, self.s.accel_m_s2, self.s.yaw_accel_rad_s2]) * dt
        self._cmd_filt += np.clip(target - self._cmd_filt, -lim, lim)

    def _locomotion_torques(self, x: BodyState, t: float, dt: float, cmd: VelocityCommand) -> np.ndarray:
        """Trot or balance stand: the gait's MPC step (switching stand <-> walk at step
        boundaries), the body's reference motion, the swing footholds, a new MPC solve on each
        step's first tick, then the legs' forces as joint torques (plus joint damping)."""
        gait = self._gait_tick(x, t)
        v_world = self._walk_reference(x, dt, cmd) if self._mode == "walk" else self._stand_velocity(x)
        yaw_rate = self._cmd_filt[2] if self._mode == "walk" else 0.0
        feet_b, J, v_b = self.four.kinematics(x.q, x.qd)
        feet = _Feet(body=feet_b, world=x.p_origin + feet_b @ x.R.T, v_body=v_b)
        self._update_footholds(x, gait, feet, v_world, yaw_rate)
        if gait.new_step:
            self._mpc_step = gait.step
            self._solve_mpc(x, gait.step, v_world, yaw_rate, feet.world)
        f_leg = self._leg_forces(x, gait, feet)
        tau = np.einsum("lji,lj->li", J, f_leg) - self.s.joint_kd * x.qd
        return tau.ravel()

    def _gait_tick(self, x: BodyState, t: float) -> _GaitTick:
        """Where the gait is at ``t``. On the first tick of an MPC step (after the first) a stand
        asked to walk, or to turn further than the turn tolerance allows, starts the trot, and a
        trot at a half cycle that is ready to stand stops; either restarts the gait at step 0."""
        s = self.s
        n_seg = self._gait.segments
        step_f = (t - self._gait_t0) / s.mpc.dt_s
        step = int(math.floor(step_f + 1e-9))
        new_step = step != self._mpc_step
        if new_step and step > 0:
            if self._mode == "stand" and self._requested == "walk":
                self._enter_walk(x, t)
                step, step_f, new_step = 0, 0.0, True
            elif self._mode == "stand" and self._stop_yaw is not None and \
                    abs(self._stop_yaw - self._yaw_unwrapped) > 3 * s.turn_tolerance_rad + math.radians(2.0):
                self._enter_walk(x, t)  # turn in place to the stop yaw, then stand again
                step, step_f, new_step = 0, 0.0, True
            elif self._mode == "walk" and step % (n_seg // 2) == 0 and self._ready_to_stand(x):
                self._enter_stand(x, t)
                step, step_f, new_step = 0, 0.0, True
        sub = min(max(step_f - step, 0.0), 1.0)
        swing_phase = self._gait.swing_phase(step, sub)
        return _GaitTick(step=step, new_step=new_step, swing_phase=swing_phase, swinging=swing_phase >= 0,
                         swing_s=s.mpc.dt_s * (n_seg - self._gait.durations[0]) if self._gait is self.trot else 0.0,
                         stance_s=s.mpc.dt_s * self._gait.durations[0])

    def _walk_reference(self, x: BodyState, dt: float, cmd: VelocityCommand) -> np.ndarray:
        """Move the walking reference: filter the command (or, once a stand is requested, zero
        speed and a turn toward the stop yaw), advance the position and yaw targets, keep them
        within their leads of the body; returns the reference velocity (world) [m/s]."""
        s = self.s
        if self._requested == "walk":
            target = cmd.as_array()
        else:
            target = np.zeros(3)
            if self._stop_yaw is not None:
                err = self._stop_yaw - self._yaw_unwrapped
                target[2] = float(np.clip(s.turn_gain * err, -1.0, 1.0))
        self._filter_command(target, dt)
        v_world = rz(self._yaw_unwrapped) @ np.array([self._cmd_filt[0], self._cmd_filt[1], 0.0])
        self._p_des += v_world[:2] * dt
        lead = self._p_des - x.p_com[:2]
        nl = np.linalg.norm(lead)
        if nl > s.position_lead_max_m:
            self._p_des = x.p_com[:2] + lead * (s.position_lead_max_m / nl)
        self._yaw_des += self._cmd_filt[2] * dt
        self._yaw_des = self._yaw_unwrapped + float(np.clip(self._yaw_des - self._yaw_unwrapped,
                                                            -s.yaw_lead_max_rad, s.yaw_lead_max_rad))
        return v_world

    def _stand_velocity(self, x: BodyState) -> np.ndarray:
        """The standing reference velocity (world) [m/s]: zero, or, caught with a target (see
        :meth:`catch`), toward the target at a speed that falls with the distance, so the
        velocity cost does not hold the body back (with a still reference the MPC creeps there
        over seconds)."""
        if not self._catch_target:
            return np.zeros(3)
        err = self._p_des - x.p_com[:2]
        v = CATCH_GAIN_PER_S * err
        n = float(np.hypot(*v))
        if n > CATCH_SPEED_M_S:
            v *= CATCH_SPEED_M_S / n
        return np.array([v[0], v[1], 0.0])

    def _update_footholds(self, x: BodyState, gait: _GaitTick, feet: _Feet, v_world: np.ndarray,
                          yaw_rate: float) -> None:
        """Footholds of the swinging legs: the hip predicted at touchdown plus the Raibert
        offset. They move slowly, so they are refreshed at lift-off, at every MPC step and every
        ``foothold_every_ticks`` between; a leg's swing starts where its foot lifted off."""
        swinging = gait.swinging
        lifted = swinging & ~self._was_swing
        self._swing_p0[lifted] = feet.world[lifted]
        self._foothold_ticks += 1
        if swinging.any() and (gait.new_step or lifted.any() or self._foothold_ticks >= self.s.foothold_every_ticks):
            self._foothold_ticks = 0
            t_rem = (1.0 - gait.swing_phase) * gait.swing_s                  # (4,)
            yaw_td = self._yaw_unwrapped + yaw_rate * t_rem
            c, sn = np.cos(yaw_td), np.sin(yaw_td)
            sh = self.shoulders_b @ rz(-yaw_rate * gait.stance_s / 2).T - self.body.com_offset_m
            hip_td = x.p_com + np.outer(t_rem, v_world)
            hip_td[:, 0] += c * sh[:, 0] - sn * sh[:, 1]
            hip_td[:, 1] += sn * sh[:, 0] + c * sh[:, 1]
            fh = raibert_footholds(hip_td, x.v_com, v_world, yaw_rate, gait.stance_s, self.com_height_m,
                                   self.foot_z_m, self.s.swing)
            self._foothold[swinging] = fh[swinging]
        self._was_swing = swinging

    def _leg_forces(self, x: BodyState, gait: _GaitTick, feet: _Feet) -> np.ndarray:
        """(4, 3) foot forces in the body frame: a stance foot pushes with the MPC force and damps
        its motion relative to the ground; a swing foot follows its swing curve by PD."""
        s = self.s
        swinging = gait.swinging
        f_leg = -self._forces @ x.R                                          # rows: R^T (-f)
        v_still_b = -(x.R.T @ x.v_origin) - _cross_rows(x.omega_body, feet.body)
        f_leg += s.stance_kd * (v_still_b - feet.v_body)
        if swinging.any():
            p_w, v_w = swing_points(self._swing_p0[swinging], self._foothold[swinging], s.swing.apex_m,
                                    gait.swing_phase[swinging], max(gait.swing_s, 1e-3),
                                    s.swing.xy_fraction_at(math.hypot(self._cmd_filt[0], self._cmd_filt[1])),
                                    s.swing.touchdown_depth_m)
            p_des_b = (p_w - x.p_origin) @ x.R
            v_des_b = (v_w - x.v_origin) @ x.R - _cross_rows(x.omega_body, p_des_b)
            f_leg[swinging] = (self._kp_swing * (p_des_b - feet.body[swinging])
                               + s.swing.kd * (v_des_b - feet.v_body[swinging]))
        return f_leg

    def _ready_to_stand(self, x: BodyState) -> bool:
        if self._requested != "stand":
            return False
        if np.max(np.abs(self._cmd_filt[:2])) > 0.05 or abs(self._cmd_filt[2]) > 0.1:
            return False
        if self._stop_yaw is not None and abs(self._stop_yaw - self._yaw_unwrapped) > self.s.turn_tolerance_rad:
            return False
        return float(np.linalg.norm(x.v_com[:2])) < 0.15

    def _solve_mpc(self, x: BodyState, step: int, v_world: np.ndarray, yaw_rate: float, feet_w: np.ndarray) -> None:
        s = self.s.mpc
        table = self._gait.table(step, s.horizon)
        contact_now = table[0]
        feet_now = np.where(contact_now[:, None], feet_w, self._foothold)
        x0 = np.concatenate([[x.rpy[0], x.rpy[1], self._yaw_unwrapped], x.p_com, x.omega_world, x.v_com, [1.0]])
        # slow integral action on height and level (model mismatch: leg dynamics, contact softness)
        ki, lim = self.s.trim_gain_per_s * s.dt_s, self.s.trim_max
        if self._mode == "walk":  # four feet down hold level and height without it
            self._trim += np.clip(ki * (np.array([0.0, 0.0, self.ground_z_m + self.com_height_m]) - x0[[0, 1, 5]]),
                                  -1e-3, 1e-3)
            self._trim = np.clip(self._trim, -lim, lim)
        p_ref = x.p_com[:2] if (self._catch_target and self._mode == "stand") else self._p_des
        ref = reference_trajectory(x0, np.append(p_ref, 0.0), self._yaw_des, v_world, yaw_rate,
                                   self.ground_z_m + self.com_height_m + self._trim[2], s.horizon, s.dt_s)
        ref[:, 0:2] += self._trim[0:2]
        # feet relative to the COM predicted at each step (moving with the reference velocity)
        com_k = x.p_com[None, :] + np.cumsum(np.vstack([np.zeros((1, 3)), ref[:-1, 9:12]]), axis=0) * s.dt_s
        com_k[:, 2] = x.p_com[2]
        feet = feet_now[None, :, :] - com_k[:, None, :]
        qp = self.mpc.build(x0, ref, feet, table)
        try:
            sol = self.mpc.solve(qp)
        except SolveError:
            self.solve_failures += 1
            self._forces = np.where(contact_now[:, None], self._forces, 0.0)
            return
        self.last_qp, self.last_solution = qp, sol
        self.solve_times_s.append(sol.solve_time_s)
        self.build_times_s.append(sol.build_time_s)
        self._forces = sol.forces[0].copy()
        self._contact = contact_now
