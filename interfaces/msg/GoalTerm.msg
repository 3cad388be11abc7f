# One term of a goal: its kind, the chain link it applies to and that kind's fields.
# ComputeIK's request carries a list of them (all hard terms met: success). Fields a kind
# does not use are ignored; each used field is checked (NaN, a zero axis, a negative
# tolerance, an unknown link or kind are refused with INVALID_GOAL_CONSTRAINTS).
#
# Frames: target, point, normal and direction are given in frame_id (empty: the chain's
# base frame; another link of the URDF: resolved at the current joints, as target_pose's
# frame). axis is in the frame of the term's link (a tool axis). position_bounds and
# rotation_bounds are in the target's frame.
#
# kind    fields used (besides link and name)
# pose          target, position_tolerance, orientation_tolerance
# position      point, position_tolerance
# free_axis     target, axis, position_tolerance, orientation_tolerance
# axis_bounds   target, position_bounds, rotation_bounds
# look_at       point, axis, orientation_tolerance
# plane         point, normal, position_tolerance
# line          point, direction, position_tolerance
# posture       weight, q_ref            (soft: never turns a success into a failure)
# displacement  weight                   (soft: pull toward the seed)
# limit_margin  weight                   (soft: away from the joint limits)
# manipulability weight                  (soft: away from singular configurations)

string POSE=pose
string POSITION=position
string FREE_AXIS=free_axis
string AXIS_BOUNDS=axis_bounds
string LOOK_AT=look_at
string PLANE=plane
string LINE=line
string POSTURE=posture
string DISPLACEMENT=displacement
string LIMIT_MARGIN=limit_margin
string MANIPULABILITY=manipulability

string kind                            # one of the constants above
string name                            # unique within the request; empty: the kind
string link                            # a link of the chain; empty: the chain's tip
string frame_id                        # frame of target, point, normal, direction; empty: base
geometry_msgs/Pose target              # pose, free_axis, axis_bounds: the link's target [m]
geometry_msgs/Point point              # position, look_at, plane, line: a point [m]
geometry_msgs/Vector3 axis             # free_axis, look_at: direction in the link frame [-]
geometry_msgs/Vector3 normal           # plane: the plane's normal [-]
geometry_msgs/Vector3 direction        # line: the line's direction [-]
geometry_msgs/Vector3 position_bounds  # axis_bounds: half-widths of a box in the target frame [m]
geometry_msgs/Vector3 rotation_bounds  # axis_bounds: bounds of the rotation vector [rad]; inf: free
float64 position_tolerance             # [m]; 0: the node's etol
float64 orientation_tolerance          # [rad]; 0: the node's orientation_tolerance
float64 weight                         # soft terms: weight [-]; 0 for a hard term
float64[] q_ref                        # posture: joints in chain order [rad or m]; empty: the
                                       # solver's preferred posture
