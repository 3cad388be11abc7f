"""Streamed motions near an obstacle on the node: a servo line and a direct joint run toward a
box on the table slow down and stop short of it, the flag raised with the reason naming the
two bodies and their distance.

Every command is checked with an independent exact check (coal, built here): it keeps the
motions' floor (half of collision_margin: answers keep all of it), as does the straight
motion between two commands; the harness checks the velocity caps of every command, and
these tests the acceleration caps of the steps (the stop included) and the slow-down rule.
"""

import re

import numpy as np
from visualization_msgs.msg import Marker, MarkerArray

from blind_search_ik.app import outcomes as oc
from blind_search_ik.app.motion_guard import MIN_SCALE, slowdown_scale
from blind_search_ik.ros.conversions import stamp_text
from ros_collision_helpers import (MARGIN, SCENE, SEED, TABLE_YAML,  # noqa: F401
                                   _clearance_kernels_compiled, _interfaces, arm_chain,
                                   coal_check, marker)

BOX = (0.40, 0.0, 0.52), (0.12, 0.06, 0.40)  # centre, edges [m]: on the table, in the sweep
BOX_YAML = (f"box: {{type: box, size: {list(BOX[1])}, xyz: {list(BOX[0])}}}")
FAR = np.array(SEED) * [-1.0, 1.0, 1.0, 1.0]  # SEED mirrored: j1 sweeps through the box
FLOOR = 0.5 * MARGIN
SLOWDOWN = 0.1
RATE, ACC_TIME = 50.0, 0.2


def steps_of(r, start):
    """``(Q (k+1, n), D (k, n))``: the start and every command's positions, and the steps."""
    Q = np.vstack([np.asarray(start, float)] + [sp.position for sp in r.setpoints])
    return Q, np.diff(Q, axis=0)


def assert_ramped(D, caps, acc):
    """Every step within the velocity caps, and every change of step (from rest, to rest)
    within the acceleration caps."""
    assert np.all(np.abs(D) <= caps * (1 + 1e-9) + 1e-12)
    changes = np.diff(np.vstack([np.zeros(D.shape[1]), D]), axis=0)
    assert np.all(np.abs(changes) <= acc * (1 + 1e-6) + 1e-12), np.abs(changes).max()


def assert_clear(Q, check, floor):
    """Each command, and the straight motion between two (every 5 mrad), keeps ``floor``."""
    for a, b in zip(Q[:-1], Q[1:]):
        k = max(1, int(np.ceil(np.max(np.abs(b - a)) / 0.005)))
        for s in np.linspace(0.0, 1.0, k + 1)[1:]:
            d = check(a + s * (b - a)).distance
            assert d >= floor, (a + s * (b - a), d)


def wait_done(r, stamp):
    """Until the target's outcome and flag are in, the arm is at rest and every command
    sent has arrived."""
    assert r.spin_until(lambda: stamp in r.diags and len(r.flags) > r.flag_index[stamp]
                        and r.node.ik.motion is None and len(r.setpoints) >= r.commands_sent,
                        timeout=60.0)
    r.h.spin_briefly()
    return r.flags[r.flag_index[stamp]]


def assert_stopped_short(r, stamp, flag, obstacle):
    assert flag is True
    assert r.spin_until(lambda: any(stamp_text(m.header.stamp) == stamp for m in r.results))
    result = next(m for m in r.results if stamp_text(m.header.stamp) == stamp)
    assert result.error_code == oc.GOAL_IN_COLLISION
    reason = r.diags[stamp]["message"]
    match = re.match(r"answer refused: collision: (\w+) and (\S+) would be (-?\d+\.\d{4}) m "
                     r"apart on (the step|its braking path) \(the motion keeps 0\.0100 m, "
                     r"collision_margin 0\.0200 m\); the motion slowed and stops before it$",
                     reason)
    assert match, reason
    assert match[1].startswith("link") and match[2] == obstacle and float(match[3]) <= FLOOR  # rounded


def test_a_servo_line_through_a_box_slows_and_stops_short(rig, coal_check):
    chain = arm_chain()
    r = rig(**dict(SCENE, collision_obstacles=f"{TABLE_YAML}\n{BOX_YAML}"), mode="servo",
            position_only=True, control_rate=RATE, acceleration_time=ACC_TIME,
            collision_slowdown_distance=SLOWDOWN)
    assert len(r.node.ik.checker.static) == 2
    stamp = r.send(chain.fk(FAR))
    flag = wait_done(r, stamp)
    assert_stopped_short(r, stamp, flag, "box")
    Q, D = steps_of(r, SEED)
    caps = np.asarray(chain.velocity) / RATE
    acc = caps / (RATE * ACC_TIME)
    assert len(D) > 20 and not np.any(D[-1])  # it moved, and it is at rest
    assert_ramped(D, caps, acc)
    check = lambda q: coal_check(q, BOX_YAML)  # noqa: E731
    assert_clear(Q, check, FLOOR)
    assert Q[-1][0] < 0.0  # short of the box (j1 = 0 is its middle)
    # the slow-down: no step faster than the scale of the distance where it started allows,
    # lowered by at most one acceleration step per period (MIN_SCALE at the least)
    speed = np.max(np.abs(D) / caps, axis=1)
    r_acc = 1.0 / (RATE * ACC_TIME)
    for k in range(1, len(D)):
        s = slowdown_scale(check(Q[k]).distance, FLOOR, SLOWDOWN)
        assert speed[k] <= min(1.0, max(s, MIN_SCALE, speed[k - 1] - r_acc)) * (1 + 1e-9) + 1e-12
    # it did slow down: from over twice the lowest scale to the lowest at its last step
    assert max(speed) > 2 * MIN_SCALE and speed[-2] <= MIN_SCALE * (1 + 1e-9)


def test_a_direct_run_stops_short_of_a_box_that_came_during_it(rig, coal_check):
    """The answer (FAR, clear of the table) and its joint path pass their checks; a box marker
    published once the run is under way lies on the path: the run slows and stops short."""
    chain = arm_chain()
    r = rig(**SCENE, control_rate=RATE, acceleration_time=ACC_TIME, velocity_limit_scale=0.25,
            collision_slowdown_distance=SLOWDOWN)
    pub = r.client.create_publisher(MarkerArray, "blind_search_ik/obstacles", 10)
    assert r.spin_until(lambda: pub.get_subscription_count() > 0)
    stamp = r.send(chain.fk(FAR))
    assert r.spin_until(lambda: len(r.setpoints) >= 2)
    pub.publish(MarkerArray(markers=[marker(Marker.ADD, xyz=BOX[0], size=BOX[1])]))
    flag = wait_done(r, stamp)
    assert len(r.node.ik.checker.live) == 1
    assert_stopped_short(r, stamp, flag, "live/0")
    Q, D = steps_of(r, SEED)
    caps = 0.25 * np.asarray(chain.velocity) / RATE
    assert len(D) > 20 and not np.any(D[-1])
    assert_ramped(D, caps, caps / (RATE * ACC_TIME))
    box = (f"box: {{type: box, size: {list(BOX[1])}, xyz: {list(BOX[0])}}}")
    assert_clear(Q, lambda q: coal_check(q, box), FLOOR)
    assert Q[-1][0] < 0.0
    # on one joint line from SEED (the run is straight from rest, slowed by one factor)
    direction = (Q[-1] - np.array(SEED)) / np.linalg.norm(Q[-1] - np.array(SEED))
    off_line = Q - np.array(SEED) - np.outer((Q - np.array(SEED)) @ direction, direction)
    assert np.max(np.abs(off_line)) <= 1e-9


def test_a_servo_line_with_trajectory_output_stops_short(rig, coal_check):
    """The same line with joint_trajectory_controller's messages (the mock controller): every
    point of every message, its braking tail included, and the straight motion between two
    points keep the floor; the arm comes to rest short of the box."""
    chain = arm_chain()
    # joint_states 30 s before they count as stale: on a loaded machine the mock
    # controller's own thread can be starved past the default 1 s, and the run then brakes
    # for that (FAILURE), not for the box
    r = rig(controller="trajectory", **dict(SCENE, collision_obstacles=f"{TABLE_YAML}\n"
                                            f"{BOX_YAML}"), mode="servo", position_only=True,
            control_rate=RATE, acceleration_time=ACC_TIME, collision_slowdown_distance=SLOWDOWN,
            joint_states_timeout=30.0)
    stamp = r.send(chain.fk(FAR))
    flag = wait_done(r, stamp)
    assert_stopped_short(r, stamp, flag, "box")
    assert len(r.setpoints) > 20
    check = lambda q: coal_check(q, BOX_YAML)  # noqa: E731
    for sp in r.setpoints:
        names = list(sp.msg.joint_names)
        index = [names.index(n) for n in chain.joint_names]
        points = np.array([np.asarray(p.positions)[index] for p in sp.msg.points])
        assert_clear(points, check, FLOOR)
    assert r.settle()
    q, _ = r.arm_joints()
    assert check(q).distance >= FLOOR and q[0] < 0.0
