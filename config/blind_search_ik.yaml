# Parameters of the blind_search_ik node, all at their defaults.
# Use: blind_search_ik_node --ros-args --params-file config/blind_search_ik.yaml
# '/**' matches the node under any namespace and name. MoveIt's names
# (kinematics_solver_timeout for timeout, position_only_ik for position_only) are left out:
# setting either name of a pair sets both.
/**:
  ros__parameters:
    # position tolerance etol: the tip must end within this distance of the target (paper: 0.02 mm) [m]; range [1e-09, 1]
    etol: 2.0e-05
    # largest accepted angle between the tip's and the target's axes [rad]; range [1e-09, 3.2]
    orientation_tolerance: 0.0001
    # Kp, weight of the position error in e_total (eq 14) [-]; range [0, 1e+06]
    Kp: 1.0
    # Ka, weight of the axis alignment errors e_ax + e_ay (eq 15) [-]; range [0, 1e+06]
    Ka: 1.0
    # e_total form: 'squared' (default, Kp (|e|/reach)^2 + Ka (e_ax + e_ay)) or 'paper' (eq 16 as written, Kp |e| + Ka (e_ax + e_ay)) [-]; one of squared, paper
    metric: "squared"
    # step rule: 'auto' (step from the current error and the chain's reach) or 'paper' (delta_theta = k |e|) [-]; one of auto, paper
    step_mode: "auto"
    # paper step rule: delta_theta = k |e| (paper: 0.2 deg/mm = 3.49) [rad/m]; range [1e-06, 10000]
    k: 3.49
    # auto step rule: delta_theta = step_gain * error / reach [-]; range [0.001, 100]
    step_gain: 0.5
    # largest step for rotary joints, delta_theta (paper: below 2 deg) [rad]; range [1e-09, 3.2]
    rotary_step: 0.3
    # largest step for sliding joints, delta_d [m]; range [1e-09, 10]
    sliding_step: 0.1
    # factor applied to the step when an iteration finds nothing better (paper: halve) [-]; range [0.01, 0.99]
    step_reduction: 0.35
    # cmax, iterations per increment before the error flag [-]; range [1, 100000]
    cmax: 150
    # iteration budget of one solve, over all increments and restarts [-]; range [1, 10000000]
    max_iterations: 20000
    # time budget of one solve (MoveIt: kinematics_solver_timeout) [s]; range [0.0001, 3600]
    timeout: 2.0
    # largest position increment toward a far target (default 100: none, one descent straight to the target, which needs fewer iterations) [m]; range [1e-06, 100]
    max_step: 100.0
    # largest orientation increment toward a far target (default 3.2, above pi: none) [rad]; range [1e-06, 3.2]
    max_rotation_step: 3.2
    # position tolerance of the intermediate increments toward a far target [m]; range [1e-09, 1]
    waypoint_tolerance: 0.01
    # restarts from other seeds within the limits when stuck [-]; range [0, 100000]
    restarts: 100
    # seed of the restart generator (solves are deterministic) [-]; range [0, 2147483647]
    random_seed: 0
    # most joints searched jointly (3^block_size combinations); longer chains are searched block by block [-]; range [1, 9]
    block_size: 7
    # weight of the pull toward the preferred posture (redundant chains) [-]; range [0, 1000]
    posture_weight: 0.0
    # weight of the pull toward the seed (small joint displacement) [-]; range [0, 1000]
    displacement_weight: 0.0
    # extrapolate along accepted steps (pattern moves) [-]
    pattern_moves: true
    # also try the minimiser of the quadratic through the iteration's own combination errors (kept only if FK says it is better) [-]
    model_steps: true
    # solve for the tip position only (MoveIt: position_only_ik) [-]
    position_only: false
    # implementation of the hot loops (FK, grid search): 'numpy', 'numba' (compiled, 2-3x faster solves; needs the optional numba package, else numpy) or 'auto' (numba when it imports); the same search up to rounding [-]; one of numpy, numba, auto
    kernel: "auto"
    # bundled robot (paper_leg, ur5, panda, gantry, snake12); used when robot_description and urdf_path are empty. All three empty: no robot until the robot_description topic brings one; targets before that are refused (flag raised, 'no robot model yet') [-]
    robot: ""
    # URDF XML text, as robot_state_publisher takes it; wins over urdf_path and robot [-]
    robot_description: ""
    # URDF file path; used when robot_description is empty [-]
    urdf_path: ""
    # chain base link, the frame targets are solved in; empty: the bundled robot's, or the URDF root [-]
    base_link: ""
    # chain tip link driven to the target; empty: the bundled robot's, or the last link before the URDF tree branches [-]
    tip_link: ""
    # 'direct': publish only the final solution; 'servo': stream velocity-limited setpoints along a straight line at control_rate [-]; one of direct, servo
    mode: "direct"
    # servo setpoint rate; the period is the dt of the velocity cap [Hz]; range [1, 1000]
    control_rate: 50.0
    # fraction of the URDF velocity limits no command may exceed, in every mode and output type; in (0, 1] (0 is refused: for pure IK use command_out_type none) [-]; range [0, 1]
    velocity_limit_scale: 1.0
    # velocity limit of the joints whose URDF gives none (no <limit>, or velocity 0), unless velocity_limits names them; 0: unset, and commanding such a joint is refused [rad/s or m/s]; range [0, 1000]
    default_velocity_limit: 0.0
    # per-joint velocity limits 'joint=value' [rad/s or m/s] for joints whose URDF gives none, or to lower a URDF limit (a value above the URDF's is refused) [-]
    velocity_limits: []
    # direct mode: an answer that moves any joint further than this from the measured (or last commanded) joints is refused with the flag raised, and nothing moves; 0: no bound (never with hardware) [rad or m]; range [0, 100]
    max_joint_displacement: 1.0
    # a target whose header stamp is set and older than this (node clock) is refused as a stale target; a zero stamp means now; 0: no bound [s]; range [0, 3600]
    max_target_age: 1.0
    # streamed motions (servo, and direct steps) ramp up and down: a joint takes this long to reach its velocity cap from rest, so no step of the commanded velocity exceeds cap / acceleration_time x period (URDF has no acceleration limits); 0 turns the ramp off [s]; range [0, 10]
    acceleration_time: 0.2
    # servo: tip speed along the line [m/s]; range [0.0001, 10]
    servo_linear_speed: 0.25
    # servo: tip rotation speed [rad/s]; range [0.0001, 50]
    servo_angular_speed: 1.0
    # servo: a run that has not reached its target after this long (counted in control periods; periods paused by stale joint_states do not count) ends with the flag raised (TIMED_OUT), the last command holding; 0: no bound [s]; range [0, 3600]
    servo_timeout: 60.0
    # the measured joints (joint_states topic, matched by name) seed solves and frame transforms and start every motion. 'auto': required for the controller outputs (trajectory, multi_array: targets are refused until a complete message arrives); joint_state and none outputs run open loop from initial_positions until joint states arrive, then follow them. 'true': required for every output. 'false': never read (a WARN at start; simulation with no controller only) [-]; one of auto, true, false
    use_joint_states: "auto"
    # joint states older than this (by header.stamp when set, else by arrival) are stale: targets are refused, a motion brakes to rest and holds with the flag raised, and resumes from rest once they are fresh. 0: never stale [s]; range [0, 60]
    joint_states_timeout: 1.0
    # message type of the commands (moveit_servo's name): 'joint_state' sensor_msgs/JointState, 'trajectory' trajectory_msgs/JointTrajectory (for joint_trajectory_controller), 'multi_array' std_msgs/Float64MultiArray in command_joints order (for forward_position_controller), 'none': no commands (pure IK: answers on ik_result and ik_error only) [-] (read-only: set at startup); one of joint_state, trajectory, multi_array, none
    command_out_type: "joint_state"
    # topic of the commands [-] (read-only: set at startup)
    command_out_topic: "joint_setpoints"
    # joint order of the commands (the controller's 'joints' parameter); unset or []: chain order. Each chain joint exactly once; joints outside the chain (a gripper, a torso) may be listed too and are held at their measured positions [-]
    command_joints: []
    # joints before the first setpoint, base to tip; unset or []: mid-limits [rad or m]
    initial_positions: []
    # goal of a target_pose message, for goal_link: 'pose' (at the pose), 'position' (its origin at the position, any orientation), 'free_axis' (its goal_axis along the target's same axis, the rotation about it free), 'axis_bounds' (within goal_position_bounds and goal_rotation_bounds in the target frame), 'look_at' (its goal_axis pointing at the target's position); mode servo takes 'pose' only. Tolerances: etol and orientation_tolerance [-]; one of pose, position, free_axis, axis_bounds, look_at
    goal: "pose"
    # the chain link the goals of target_pose and target_point apply to; empty: the chain's tip [-]
    goal_link: ""
    # goal free_axis and look_at: the axis [x, y, z] in goal_link's frame (a tool axis, normalised; zero is refused); unset or []: [0, 0, 1] [-]
    goal_axis: []
    # goal axis_bounds: half-widths [x, y, z] of a box about the target position, in the target frame (.inf: free); required by goal axis_bounds [m]
    goal_position_bounds: []
    # goal axis_bounds: bounds [x, y, z] of the rotation vector from the target to goal_link, in the target frame (.inf: free); required by goal axis_bounds [rad]
    goal_rotation_bounds: []
    # goal of a target_point message (geometry_msgs/PointStamped), for goal_link: 'position' (its origin at the point) or 'look_at' (its goal_axis pointing at the point); mode direct only [-]; one of position, look_at
    target_point_goal: "position"
    # 'auto': answers are kept at least collision_margin from the robot itself and the obstacles whenever the model has collision geometry on the chain; 'true': the same, and a model without such geometry is refused; 'false': never [-]; one of auto, true, false
    check_collisions: "auto"
    # the smallest allowed distance between two checked bodies; an answer closer than this is refused and nothing moves [m]; range [0, 1]
    collision_margin: 0.01
    # streamed motions (servo, and direct steps) slow down closer than this: their velocity caps scale from 1 here to 0 at half of collision_margin (the distance a motion keeps on its way), never below a tenth of them nor faster than the acceleration cap; a step that would come closer is not sent and the arm brakes from the last one; 0: no slow-down (the stop stays), else above collision_margin [m]; range [0, 10]
    collision_slowdown_distance: 0.1
    # directories collision meshes may come from, besides the AMENT_PREFIX_PATH share directories; no mesh outside them is opened [-]
    mesh_path: []
    # SRDF file whose <disable_collisions> pairs are not checked (the robot_description_semantic topic wins); empty: pairs sampled [-]
    srdf_path: ""
    # static obstacles, YAML text (docs/collisions.md): name -> {type, size|radius|length|normal, xyz, rpy, frame} [-]
    collision_obstacles: ""
