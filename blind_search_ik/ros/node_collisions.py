"""Collision checking in the node: the checker of each robot, its SRDF topic, live obstacles
from a MarkerArray topic, and the links outside the chain at their measured joints.

The rules (what is checked, what is refused) live in :mod:`..app.collision_setup` and
:mod:`..app.obstacles`; this module only feeds them from topics and parameters.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from ..app.collision_setup import COLLISION_SPEC, collision_checker
from ..app.obstacles import DELETE as m_DELETE
from ..app.obstacles import DELETEALL as m_DELETEALL
from ..app.obstacles import LiveObstacles
from .markers import marker_specs

SRDF_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                      reliability=ReliabilityPolicy.RELIABLE)
OBSTACLE_TOPICS = ("~/obstacles", "collision_objects")
# A joint outside the chain that moves less than this since the last rebuild leaves the
# checker as it is [rad or m].
POSITION_STEP = 1e-3


class NodeCollisions:
    """Collision callbacks of the node (which sets ``ik``, ``_values`` and ``_inputs``)."""

    def _collision_state(self) -> None:
        """The state before the first checker is built: no SRDF, no markers."""
        self._srdf_text, self._markers = "", {}  # ns/id -> the last ADD of each marker
        self._outside_positions: dict = {}
        self._checker_candidate = None  # (checker,) of a parameter change being applied

    def _collision_topics(self) -> None:
        """Subscribe to robot_description_semantic and the obstacle topics."""
        self._srdf_sub = self.create_subscription(
            String, "robot_description_semantic", self._on_srdf, SRDF_QOS,
            callback_group=self._inputs)
        self._obstacle_subs = [self.create_subscription(
            MarkerArray, topic, self._on_markers, 10, callback_group=self._inputs)
            for topic in OBSTACLE_TOPICS]

    def _checker_for(self, setup, values: dict, positions=None):
        """The collision checker of ``setup`` under ``values`` (None: off or no robot).

        Raises:
            ValueError: naming the collision parameter that is refused.
        """
        if setup is None:
            return None
        values = dict(values, urdf_path=values.get("urdf_path", ""))
        checker, warnings = collision_checker(setup, values, self._srdf_text, positions)
        for w in warnings:
            self.get_logger().warning(f"collision geometry: {w}")
        if checker is not None:
            self._live_into(checker)
            self.get_logger().info(
                f"collision checking on for {setup.label}: {len(checker.pairs.checked)} link "
                f"pairs, {len(checker.static)} static obstacles, collision_margin "
                f"{checker.margin:g} m")
        return checker

    def _live_into(self, checker) -> None:
        """Apply the markers received so far to ``checker``'s live obstacles."""
        base = checker.chain.base_link
        live = LiveObstacles(lambda frame: checker.T_base_frame(frame.lstrip("/") or base))
        refused = live.apply(list(self._markers.values()))
        checker.set_live_obstacles(live.obstacles())
        for why in refused:
            self.get_logger().warning(f"obstacle marker ignored: {why}")

    @staticmethod
    def _collision_changed(names: set) -> bool:
        return bool(names & set(COLLISION_SPEC))

    def _on_srdf(self, msg: String) -> None:
        if msg.data == self._srdf_text:
            return
        previous, self._srdf_text = self._srdf_text, msg.data
        try:
            checker = self._checker_for(self.ik.setup, self._values)
        except ValueError as exc:
            self._srdf_text = previous
            self.get_logger().error(f"robot_description_semantic message ignored: {exc}")
            return
        self.ik.set_checker(checker)

    def _on_markers(self, msg: MarkerArray) -> None:
        specs, refused = marker_specs(msg)
        for why in refused:
            self.get_logger().warning(f"obstacle marker ignored: {why}")
        for m in specs:
            key = f"{m.ns}/{m.id}"
            if m.action == m_DELETEALL:
                self._markers.clear()
            elif m.action == m_DELETE:
                self._markers.pop(key, None)
            else:  # ADD, and an unknown action (refused, with its reason, when applied)
                self._markers[key] = m
        checker = self.ik.checker
        if checker is not None:
            with self.ik.lock:  # no solve binds the term while the obstacles change
                self._live_into(checker)

    def _outside_joints(self, positions: dict) -> None:
        """Move the links outside the chain to measured joint positions (``joint_states``)."""
        checker = self.ik.checker
        if checker is None:
            return
        chain = set(checker.chain.joint_names)
        outside = {k: float(v) for k, v in positions.items() if k not in chain
                   and k in checker.geometry.model.joints}
        if not outside or all(abs(outside[k] - self._outside_positions.get(k, float("inf")))
                              < POSITION_STEP for k in outside):
            return
        self._outside_positions = dict(self._outside_positions, **outside)
        with self.ik.lock:
            checker.set_positions(dict(checker.positions, **outside))
