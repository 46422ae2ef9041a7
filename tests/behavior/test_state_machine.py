"""State machine transitions for free ground, a jumpable obstacle, and one too high to jump."""

import math

import numpy as np
import pytest

from jumpnav.behavior.jump_library import JumpEntry
from jumpnav.behavior.state_machine import Mode, ObstacleAhead, Phase, StateMachine, StateMachineConfig

JUMP = JumpEntry(sill_m=0.15, head_m=0.55, depth_m=0.05, payload_kg=2.25, verified=True,
                 bar_near_x_m=0.40, bar_far_x_m=0.45, landing_x_m=0.9)
WINDOW = ObstacleAhead(center_xy=np.array([3.0, 1.0]), normal=np.array([0.0, 1.0]), sill_m=0.13,
                       depth_m=0.05, clearance_m=0.60, distance_m=1.0)


def run(sm, poses, obstacle=None, speed=0.0, jump_finished_after=None, dt=0.1, goal=(9.0, 9.0)):
    decisions = []
    for k, pose in enumerate(poses):
        t = k * dt
        fin = jump_finished_after is not None and t >= jump_finished_after
        decisions.append(sm.step(t, pose, speed, np.array(pose[:2]) + [0.3, 0.0], goal, obstacle, fin))
    return decisions


def test_free_ground_walks_towards_the_waypoint_after_standing():
    sm = StateMachine(select_jump=lambda o: pytest.fail("no obstacle, no jump selection"))
    d = run(sm, [(0.0, 0.0, 1.0)] * 10)
    assert d[0].mode == Mode.STAND and d[0].phase == Phase.START
    assert d[-1].mode == Mode.WALK
    assert d[-1].yaw_des == pytest.approx(0.0)  # waypoint is +x of the robot
    np.testing.assert_allclose(d[-1].waypoint_xy, [0.3, 0.0])
    assert all(x.mode != Mode.JUMP for x in d)


def test_jumpable_obstacle_full_sequence_through_stand():
    sm = StateMachine(select_jump=lambda o: JUMP)
    takeoff, yaw = StateMachine.takeoff_pose(WINDOW, JUMP)
    np.testing.assert_allclose(takeoff, [3.0, 1.0 - 0.425])
    assert yaw == pytest.approx(math.pi / 2)
    # start, walk, see the window -> approach with the waypoint held and yaw perpendicular
    d = run(sm, [(3.0, -0.5, 0.0)] * 8, obstacle=WINDOW)
    assert d[-1].phase == Phase.APPROACH and d[-1].mode == Mode.WALK
    np.testing.assert_allclose(d[-1].waypoint_xy, takeoff)
    assert d[-1].yaw_des == pytest.approx(math.pi / 2)
    # the global waypoint moves, the held one does not
    dd = sm.step(1.0, (3.0, -0.3, 0.5), 0.3, np.array([5.0, 5.0]), (9, 9), WINDOW)
    np.testing.assert_allclose(dd.waypoint_xy, takeoff)
    # arrive at the take-off point, aligned, still: stand, then jump only after settling
    modes = []
    for k in range(10):
        dd = sm.step(2.0 + 0.1 * k, (takeoff[0], takeoff[1], yaw), 0.0, None, (9, 9), WINDOW)
        modes.append(dd.mode)
    assert modes[0] == Mode.STAND and Mode.JUMP in modes
    first_jump = modes.index(Mode.JUMP)
    assert all(m == Mode.STAND for m in modes[:first_jump])
    # jumping until the controller reports landing, then stand, then walk
    dd = sm.step(3.5, (3.0, 1.3, yaw), 0.5, None, (9, 9), None, jump_finished=False)
    assert dd.mode == Mode.JUMP
    dd = sm.step(4.0, (3.0, 1.5, yaw), 0.0, None, (9, 9), None, jump_finished=True)
    assert dd.mode == Mode.STAND and dd.phase == Phase.POST_JUMP
    later = [sm.step(4.0 + 0.1 * k, (3.0, 1.5, yaw), 0.0, np.array([3.0, 1.8]), (9, 9), None).mode
             for k in range(1, 10)]
    assert later[-1] == Mode.WALK and Mode.JUMP not in later


def test_too_high_obstacle_is_never_jumped_and_reported():
    sm = StateMachine(select_jump=lambda o: None)
    d = run(sm, [(3.0, -0.5, 0.0)] * 30, obstacle=WINDOW)
    assert all(x.mode != Mode.JUMP for x in d)
    assert all(x.phase in (Phase.START, Phase.WALK) for x in d)
    assert any(x.untraversable is WINDOW for x in d)


def test_no_jump_while_moving_or_misaligned():
    sm = StateMachine(select_jump=lambda o: JUMP)
    run(sm, [(3.0, -0.5, 0.0)] * 8, obstacle=WINDOW)
    takeoff, yaw = StateMachine.takeoff_pose(WINDOW, JUMP)
    # at the point but turned 10 degrees: keeps walking (aligning), never stands to jump
    for k in range(20):
        dd = sm.step(1.0 + 0.1 * k, (takeoff[0], takeoff[1], yaw + math.radians(10)), 0.0, None, (9, 9), WINDOW)
        assert dd.mode == Mode.WALK
    # aligned but still moving fast: stands, but does not jump
    for k in range(20):
        dd = sm.step(4.0 + 0.1 * k, (takeoff[0], takeoff[1], yaw), 0.5, None, (9, 9), WINDOW)
        assert dd.mode == Mode.STAND


def test_goal_reached_stands():
    sm = StateMachine(select_jump=lambda o: None)
    d = run(sm, [(8.9, 9.0, 0.0)] * 10)
    assert d[-1].phase == Phase.GOAL and d[-1].mode == Mode.STAND


def test_config_validation():
    with pytest.raises(ValueError, match="settle_s"):
        StateMachineConfig(settle_s=0.0)
