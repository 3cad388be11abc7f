"""``blind-search-ik reach-markers``: a results file as a visualization_msgs/MarkerArray,
built here and received from the tool's process."""

import subprocess
import sys

import numpy as np
from rclpy.qos import DurabilityPolicy, QoSProfile
from visualization_msgs.msg import Marker, MarkerArray

from blind_search_ik.core.reach import ReachStudy, Targets, study_config
from blind_search_ik.core.reach.targets import planar_pose
from blind_search_ik.tools.reach_markers import marker_array, score_colours

from core_helpers import IMPORT_ROOT, package_env
from reach_helpers import planar_2r, ring_poses


def results_file(tmp_path):
    """A study of 2 rings (radius 0.3 reached, 0.7 not), 6 targets each, at a base moved
    to (0.1, 0.2): its results file and result."""
    from dataclasses import replace

    study = ReachStudy(planar_2r(), study_config(position_only=True))
    result = study.run(Targets(ring_poses((0.3, 0.7), 6)), workers=1)
    result = replace(result, T_world_base=planar_pose(0.1, 0.2, 0.0))
    path = str(tmp_path / "r.npz")
    result.save(path)
    return path, result


def test_score_colours_run_red_yellow_green():
    np.testing.assert_allclose(score_colours([0.0, 0.5, 1.0, 2.0]),
                               [[1, 0, 0, 1], [1, 1, 0, 1], [0, 1, 0, 1], [0, 1, 0, 1]])


def test_marker_array_of_a_results_file(tmp_path):
    """Marker 0: the 6 reached points (in the nominal frame: moved by the base placement),
    one colour each from its score; marker 1: the 6 unreached, grey."""
    _, result = results_file(tmp_path)
    msg = marker_array(result, "world", 0.02)
    assert [m.id for m in msg.markers] == [0, 1]
    reached, missed = msg.markers
    assert reached.type == Marker.SPHERE_LIST and reached.header.frame_id == "world"
    assert len(reached.points) == 6 and len(reached.colors) == 6 and len(missed.points) == 6
    xyz = np.array([[p.x, p.y, p.z] for p in reached.points])
    np.testing.assert_allclose(xyz, result.points[:6] + [0.1, 0.2, 0.0], atol=1e-12)
    rgba = np.array([[c.r, c.g, c.b, c.a] for c in reached.colors])
    np.testing.assert_allclose(rgba, score_colours(result.score[:6]), atol=1e-6)
    assert reached.scale.x == 0.02 and (missed.color.r, missed.color.a) == (
        np.float32(0.6), 1.0)


def test_the_tool_publishes_a_latched_marker_array(ros, tmp_path):
    """The tool's process publishes once, latched: a subscriber that joins later gets it."""
    path, result = results_file(tmp_path)
    ns = ros.namespace()
    proc = subprocess.Popen([sys.executable, "-m", "blind_search_ik.tools.cli", "reach-markers",
                             path, "--topic", f"{ns}/reach_markers", "--frame", "world",
                             "--duration", "60"], cwd=IMPORT_ROOT,
                            env=package_env(ROS_DOMAIN_ID=str(ros.domain_id)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        got = []
        node = ros.plain_node("reach_markers_listener", ns)
        node.create_subscription(MarkerArray, f"{ns}/reach_markers", got.append,
                                 QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        assert ros.spin_until(lambda: got, timeout=60.0)
    finally:
        proc.terminate()
        out, err = proc.communicate(timeout=30)
    assert "# published 6 reached and 6 unreached targets" in out, err
    assert [len(m.points) for m in got[0].markers] == [6, 6]
    assert got[0].markers[0].header.frame_id == "world"


def test_a_bad_results_file_exits_2(tmp_path):
    from blind_search_ik.tools.reach_markers import main

    assert main([str(tmp_path / "missing.npz")]) == 2
