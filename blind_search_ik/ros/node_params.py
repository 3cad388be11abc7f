"""The node's parameter callbacks: validate a change, then apply it (controller, control
timer, the optional subscriptions). A mixin of :class:`~.node.BlindSearchIkNode`."""

from __future__ import annotations

from rcl_interfaces.msg import SetParametersResult
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.qos_overriding_options import QoSOverridingOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from ..app.commands import command_order
from ..app.goals import check_parameters
from ..app.robot_setup import initial_joints, load_robot_setup
from . import params
from .commands import MESSAGE_TYPES

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)
TOPIC_SOURCES = ("robot", "robot_description", "urdf_path")
OPEN_LOOP_WARNING = ("use_joint_states false: the measured joints are never read, every motion "
                     "starts from the last command; for simulation with no controller only")
GOAL_PARAMS = {"goal", "goal_link", "goal_axis", "goal_position_bounds",
               "goal_rotation_bounds", "target_point_goal", "mode"}
# Depth of the command and result publishers: a burst of targets is answered whole.
OUTPUT_DEPTH = 100


class NodeParameters:
    """Parameter handling of the node (which sets ``_values``, ``_candidate``,
    ``_topic_xml``, ``_timer``, ``_rate``, ``_timer_lock``, ``_js_sub``, ``_rd_sub``,
    ``_commands``, ``_command_kind``, ``_motion``, ``_inputs`` and ``ik``, and has the
    callbacks ``_tick``, ``_on_joint_states`` and ``_on_description_bytes``)."""

    @staticmethod
    def _model_args(values: dict) -> dict:
        return {k: values[k] for k in params.MODEL_PARAMS}

    def _on_set(self, changed: list) -> SetParametersResult:
        """Validate a change; the reason of a rejection names the parameter."""
        values = dict(self._values, **{p.name: p.value for p in changed})
        names = {p.name for p in changed}
        try:
            params.check_node_values(values)
            params.search_config(values)
            params.node_settings(values)
            candidate, setup = None, self.ik.setup
            if names & set(params.MODEL_PARAMS):
                setup = load_robot_setup(**self._model_args(values), topic_xml=self._topic_xml)
                candidate = (setup,)
            if setup is not None and "initial_positions" in names:
                initial_joints(setup.chain, values["initial_positions"])
            if setup is not None and (candidate or "command_joints" in names):
                command_order(setup.chain.joint_names, values["command_joints"], setup.model.joints)
            if setup is not None and (candidate or names & GOAL_PARAMS):
                check_parameters(params.node_settings(values), setup.chain)
        except ValueError as exc:
            self.get_logger().warning(f"parameter change refused: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        if "use_joint_states" in names and params.node_settings(values).use_joint_states \
                == "false":
            self.get_logger().warning(OPEN_LOOP_WARNING)
        self._candidate = candidate
        return SetParametersResult(successful=True)

    def _post_set(self, changed: list) -> None:
        candidate, self._candidate = self._candidate, None
        self._apply(dict(self._values, **{p.name: p.value for p in changed}))
        if candidate is not None:
            self.ik.install(candidate[0])
            self.warm_up()

    def _log_joint_state_use(self, values: dict) -> None:
        """Say at start which use of the measured joints is in force (and WARN if none)."""
        v = params.node_settings(values)
        if v.use_joint_states == "false":
            self.get_logger().warning(OPEN_LOOP_WARNING)
        elif v.measured_required:
            self.get_logger().info(f"use_joint_states {v.use_joint_states}: targets are "
                                   "refused until joint_states give every chain joint")
        else:
            self.get_logger().info(f"use_joint_states {v.use_joint_states}: open loop from "
                                   "initial_positions until joint_states arrive, then "
                                   "following them")

    def _apply(self, values: dict) -> None:
        """Take accepted parameter values: controller, timer and optional subscriptions."""
        self._values = values
        self.ik.configure(params.node_settings(values), params.search_config(values))
        if self._command_kind is None:  # command_out_type and _topic are read-only
            kind = (values["command_out_type"], values["command_out_topic"].strip())
            if kind[0] != "none":
                self._commands = self.create_publisher(
                    MESSAGE_TYPES[kind[0]], kind[1], OUTPUT_DEPTH,
                    qos_overriding_options=QoSOverridingOptions.with_default_policies())
            self._command_kind = kind
        with self._timer_lock:
            if self._rate != values["control_rate"]:
                if self._timer is not None:
                    self.destroy_timer(self._timer)
                self._rate = values["control_rate"]
                self._timer = self.create_timer(1.0 / self._rate, self._tick,
                                                callback_group=self._motion)
                if self.ik.motion is None:
                    self._timer.cancel()
        reads = params.node_settings(values).reads_joint_states
        self._js_sub = self._toggle(self._js_sub, reads, JointState,
                                    "joint_states", self._on_joint_states, qos_profile_sensor_data,
                                    self._inputs)
        if self._js_sub is None:
            self.ik.set_measured(None)
        use_topic = not any(values[k].strip() for k in TOPIC_SOURCES)
        self._rd_sub = self._toggle(self._rd_sub, use_topic, String, "robot_description",
                                    self._on_description_bytes, LATCHED,
                                    raw=True)
        self._topic_xml = self._topic_xml if use_topic else None

    def _toggle(self, sub, wanted: bool, msg_type, topic: str, callback, qos, group=None,
                raw: bool = False):
        """Create or destroy an optional subscription; returns it (or None)."""
        if wanted and sub is None:
            return self.create_subscription(msg_type, topic, callback, qos,
                                            callback_group=group, raw=raw)
        if not wanted and sub is not None:
            self.destroy_subscription(sub)
            return None
        return sub


__all__ = ["LATCHED", "TOPIC_SOURCES", "OUTPUT_DEPTH", "OPEN_LOOP_WARNING", "NodeParameters"]
