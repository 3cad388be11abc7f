# The outcome of one inverse-kinematics solve.

# error_code values (MoveIt's MoveItErrorCodes numbers).
int32 SUCCESS=1                    # solved within the tolerances
int32 FAILURE=99999                # failed for a reason not listed below
int32 NO_IK_SOLUTION=-31           # the search ended without meeting the tolerances
int32 TIMED_OUT=-6                 # the time budget ran out
int32 PREEMPTED=-7                 # a newer target or a cancel replaced this solve
int32 INVALID_GOAL_CONSTRAINTS=-16 # the target or goal is malformed (e.g. non-finite, zero quaternion, zero axis)
int32 INVALID_ROBOT_STATE=-17      # the seed joints are unusable (missing chain joints, non-finite)
int32 FRAME_TRANSFORM_FAILURE=-21  # the target's frame is not the chain's base frame and cannot be mapped

std_msgs/Header header             # the target's header, copied verbatim
int32 error_code                   # one of the constants above
string message                     # human-readable outcome, e.g. which budget ran out
sensor_msgs/JointState solution    # chain joints by name; position in radians (metres for prismatic)
float64 position_error             # distance from the chain tip to the target, metres
float64 orientation_error          # angle of the rotation from the tip to the target, radians
uint32 iterations                  # search iterations used
float64 solve_time                 # wall time of the solve, seconds
string[] term_names                # the goal's terms (empty for a plain pose goal)
float64[] term_errors              # each term's error at solution, in its unit (m, rad or its
                                   # cost), one per term_names
