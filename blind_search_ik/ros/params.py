"""The node's ROS parameters: declarations, descriptors, MoveIt aliases, validation.

Every :class:`~blind_search_ik.core.config.SearchConfig` field is a parameter
whose descriptor (description with units, FloatingPointRange / IntegerRange)
comes from ``core.config.SPEC``; ``app.settings.NODE_SPEC`` adds the node's own.
"""

from __future__ import annotations

from dataclasses import fields

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType)
from rclpy.exceptions import ParameterUninitializedException
from rclpy.exceptions import InvalidTopicNameException
from rclpy.parameter import Parameter
from rclpy.validate_topic_name import validate_topic_name

from ..app.commands import COMMAND_TYPES
from ..app.settings import (DOUBLE_ARRAY, JOINT_STATE_USES, MODEL_PARAMS, MODES, NODE_SPEC,
                            POINT_GOALS, STRING_ARRAY, TARGET_GOALS, NodeSettings,
                            joint_state_use)
from ..core.config import CHOICES, SPEC, SearchConfig
from ..core.robots import ROBOTS

__all__ = ["NODE_SPEC", "MODEL_PARAMS", "MODES", "ALIASES", "all_specs", "declare",
           "current_values", "mirror_aliases", "startup_aliases", "alias_conflicts",
           "search_config", "node_settings",
           "check_node_values", "default_yaml", "parameters_markdown"]

# MoveIt's names -> SearchConfig fields; both names stay equal (the pre-set hook).
ALIASES = {"kinematics_solver_timeout": "timeout", "position_only_ik": "position_only"}
CONFIG_DEFAULTS = {f.name: f.default for f in fields(SearchConfig)}
ARRAY_TYPES = {DOUBLE_ARRAY: Parameter.Type.DOUBLE_ARRAY, STRING_ARRAY: Parameter.Type.STRING_ARRAY}
CHOICE_PARAMS = {"mode": MODES, "command_out_type": COMMAND_TYPES,
                 "use_joint_states": JOINT_STATE_USES, "goal": TARGET_GOALS,
                 "target_point_goal": POINT_GOALS}
# Parameters that are lists and start unset (None): the settings take () for them.
LIST_PARAMS = ("initial_positions", "command_joints", "velocity_limits", "goal_axis",
               "goal_position_bounds", "goal_rotation_bounds")
# Fixed at startup (as in moveit_servo): the publisher's type and topic.
READ_ONLY = ("command_out_type", "command_out_topic")


def all_specs() -> dict:
    """name -> (default, lower, upper, unit, description, choices) of every parameter."""
    out = {}
    for name, (lo, hi, unit, text) in SPEC.items():
        out[name] = (CONFIG_DEFAULTS[name], lo, hi, unit, text, CHOICES.get(name))
    for alias, field in ALIASES.items():
        _, lo, hi, unit, _, choices = out[field]
        out[alias] = (CONFIG_DEFAULTS[field], lo, hi, unit, f"MoveIt name of {field}; "
                      f"setting either sets both", choices)
    for name, (default, lo, hi, unit, text) in NODE_SPEC.items():
        default = ARRAY_TYPES.get(default, default)
        out[name] = (default, lo, hi, unit, text, CHOICE_PARAMS.get(name))
    return out


def descriptor(name: str, default, lower, upper, unit: str, text: str,
               choices=None) -> ParameterDescriptor:
    """ParameterDescriptor with the unit, the range and the choices in it."""
    d = ParameterDescriptor(name=name, description=f"{text} [{unit}]",
                            read_only=name in READ_ONLY)
    if d.read_only:
        d.description += " (read-only: set at startup)"
    if isinstance(default, bool) or isinstance(default, Parameter.Type):
        return d
    if isinstance(default, int):
        d.integer_range = [IntegerRange(from_value=int(lower), to_value=int(upper), step=1)]
        d.description += f"; range [{lower}, {upper}]"
    elif isinstance(default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(lower),
                                                     to_value=float(upper), step=0.0)]
        d.description += f"; range [{lower:g}, {upper:g}]"
    elif choices:
        d.additional_constraints = f"one of: {', '.join(choices)}"
        d.description += f"; one of {', '.join(choices)}"
    return d


# Parameters that take more than one type: use_joint_states is "auto", "true", "false" or a bool.
DYNAMIC = ("use_joint_states",)


def declare(node) -> None:
    """Declare every parameter on ``node`` (overrides and --params-file apply)."""
    for name, (default, lo, hi, unit, text, choices) in all_specs().items():
        d = descriptor(name, default, lo, hi, unit, text, choices)
        d.dynamic_typing = name in DYNAMIC
        if default is Parameter.Type.DOUBLE_ARRAY:
            d.type = ParameterType.PARAMETER_DOUBLE_ARRAY
        elif default is Parameter.Type.STRING_ARRAY:
            d.type = ParameterType.PARAMETER_STRING_ARRAY
        node.declare_parameter(name, default, d)


def current_values(node) -> dict:
    """name -> value of every declared parameter (None when unset)."""
    out = {}
    for name in all_specs():
        try:
            out[name] = node.get_parameter(name).value
        except ParameterUninitializedException:
            out[name] = None
    return out


def mirror_aliases(params: list) -> list:
    """Pre-set hook: setting ``timeout`` also sets ``kinematics_solver_timeout`` and back."""
    names = {p.name for p in params}
    pairs = dict(ALIASES)
    pairs.update({field: alias for alias, field in ALIASES.items()})
    extra = [Parameter(pairs[p.name], p.type_, p.value) for p in params
             if p.name in pairs and pairs[p.name] not in names]
    return list(params) + extra


def startup_aliases(values: dict) -> dict:
    """Changes that make the two names of an aliased field equal at startup.

    A MoveIt name given a non-default value (in a parameter file or an
    override) wins over the default of the field; if both were changed, the
    field's own name wins.
    """
    changes = {}
    for alias, field in ALIASES.items():
        if values[alias] == values[field]:
            continue
        if values[field] == CONFIG_DEFAULTS[field]:
            changes[field] = values[alias]
        else:
            changes[alias] = values[field]
    return changes


def alias_conflicts(values: dict) -> list:
    """Warnings for alias pairs whose two names were both given, with different values.

    Call with the values as set at startup, before :func:`startup_aliases` is applied.
    """
    out = []
    for alias, field in ALIASES.items():
        default = CONFIG_DEFAULTS[field]
        if values[alias] != values[field] and values[alias] != default and \
                values[field] != default:
            out.append(f"{field} ({values[field]!r}) and its MoveIt name {alias} "
                       f"({values[alias]!r}) were both set, to different values; "
                       f"using {field}: {values[field]!r}")
    return out


def search_config(values: dict) -> SearchConfig:
    """Build the SearchConfig from parameter values (raises ValueError naming the field)."""
    return SearchConfig(**{name: values[name] for name in SPEC})


def node_settings(values: dict) -> NodeSettings:
    """Build the node's NodeSettings from parameter values (raises ValueError naming it)."""
    return NodeSettings.from_values(dict(values, **{name: values.get(name) or ()
                                                    for name in LIST_PARAMS}))


def check_node_values(values: dict) -> None:
    """Validate the node's own parameters that descriptors cannot check.

    Raises:
        ValueError: naming the parameter and what is allowed.
    """
    joint_state_use(values["use_joint_states"])
    for name, choices in CHOICE_PARAMS.items():
        if name != "use_joint_states" and values[name] not in choices:
            raise ValueError(f"{name} must be one of {choices}, got {values[name]!r}")
    try:
        validate_topic_name(values["command_out_topic"].strip())
    except InvalidTopicNameException as exc:
        raise ValueError(f"command_out_topic {values['command_out_topic']!r} is not a topic "
                         f"name: {str(exc).splitlines()[0]}") from None
    robot = values["robot"].strip()
    if robot and robot not in ROBOTS:
        raise ValueError(f"robot: unknown bundled robot {robot!r}; known robots: "
                         f"{', '.join(ROBOTS)}")


def _yaml_value(default) -> str:
    """A default as the YAML file writes it."""
    if isinstance(default, Parameter.Type):
        return "[]"
    if isinstance(default, bool):
        return "true" if default else "false"
    if isinstance(default, str):
        return f'"{default}"'
    if isinstance(default, float):  # YAML 1.1 needs the dot: 2.0e-05, not 2e-05
        return repr(default) if "." in repr(default) else repr(default).replace("e", ".0e")
    return str(default)


def default_yaml() -> str:
    """Text of ``config/blind_search_ik.yaml``: every parameter at its default, commented.

    Regenerate with ``python -c "from blind_search_ik.ros.params import default_yaml as
    y; print(y(), end='')" > config/blind_search_ik.yaml``.
    """
    lines = ["# Parameters of the blind_search_ik node, all at their defaults.",
             "# Use: blind_search_ik_node --ros-args --params-file config/blind_search_ik.yaml",
             "# '/**' matches the node under any namespace and name. MoveIt's names",
             f"# ({', '.join(f'{a} for {f}' for a, f in ALIASES.items())}) are left out:",
             "# setting either name of a pair sets both.",
             "/**:", "  ros__parameters:"]
    for name, (default, lo, hi, unit, text, choices) in all_specs().items():
        if name in ALIASES:
            continue
        d = descriptor(name, default, lo, hi, unit, text, choices)
        lines.append(f"    # {d.description}")
        lines.append(f"    {name}: {_yaml_value(default)}")
    return "\n".join(lines) + "\n"


def _markdown_range(default, lo, hi, choices) -> str:
    """The allowed values of a parameter, for the Markdown table."""
    if isinstance(default, bool):
        return "true, false"
    if isinstance(default, Parameter.Type):
        return "list"
    if isinstance(default, int):
        return f"[{lo}, {hi}]"
    if isinstance(default, float):
        return f"[{lo:g}, {hi:g}]"
    return ", ".join(f"`{c}`" for c in choices) if choices else "text"


def parameters_markdown() -> str:
    """Text of ``docs/parameters.md``: every parameter, from the same table as the YAML file.

    Regenerate with ``python -c "from blind_search_ik.ros.params import parameters_markdown
    as m; print(m(), end='')" > docs/parameters.md``.
    """
    lines = ["# Parameters", "",
             "<!-- Generated by blind_search_ik.ros.params.parameters_markdown(); do not edit.",
             "     Regenerate: python -c \"from blind_search_ik.ros.params import "
             "parameters_markdown as m; print(m(), end='')\" > docs/parameters.md -->", "",
             "Every parameter of the node, at its default. The same table "
             "(`core.config.SPEC` for the search, `app.settings.NODE_SPEC` for the node) "
             "gives the ROS parameter descriptors (units, ranges; `ros2 param describe`) and "
             "`config/blind_search_ik.yaml`; a test keeps this file equal to it.", "",
             "A bad value is refused with the reason when it is set; an accepted search value "
             "applies from the next solve. `command_out_type` and `command_out_topic` are "
             "read-only (set at start-up). Floating-point parameters need a decimal point on "
             "the command line (`-p timeout:=2.0`; `timeout:=2` is an integer and refused). "
             f"MoveIt's names ({', '.join(f'`{a}` for `{f}`' for a, f in ALIASES.items())}) "
             "are aliases: setting either name of a pair sets both.", ""]
    groups = (("Search", [n for n in SPEC]), ("Node", [n for n in NODE_SPEC]))
    specs = all_specs()
    for title, names in groups:
        lines += [f"## {title}", "", "| parameter | default | unit | allowed | meaning |",
                  "|---|---|---|---|---|"]
        for name in names:
            default, lo, hi, unit, text, choices = specs[name]
            shown = _yaml_value(default)
            if isinstance(default, Parameter.Type):
                shown = "unset"
            elif isinstance(default, str) and default:
                shown = default
            text = text.replace("|", "\\|")
            if name in READ_ONLY:
                text += " (read-only: set at start-up)"
            lines.append(f"| `{name}` | `{shown}` | {unit} | "
                         f"{_markdown_range(default, lo, hi, choices)} | {text} |")
        lines.append("")
    return "\n".join(lines)
