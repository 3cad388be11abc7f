<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>blind_search_ik</name>
  <version>0.1.0</version>
  <description>
    Inverse kinematics for serial-link arms by Cubero's Blind Search method: a ROS-free
    numpy core and a ROS 2 node (PoseStamped targets in; JointState, JointTrajectory or
    Float64MultiArray commands within the velocity limits and an error flag out; a stop
    service; live tuning through parameters).
  </description>
  <maintainer email="maintainers@users.noreply.blindsearchik.example">Blindsearchik maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <!-- MarkerArray: live obstacles (ros/markers.py) and blind-search-ik reach-markers -->
  <exec_depend>visualization_msgs</exec_depend>
  <!-- IkResult and ComputeIK (interfaces/): without it the node runs with no compute_ik
       service and no ik_result topic -->
  <exec_depend>blind_search_ik_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- yourdfpy (URDF parsing) through rosdep's pip key -->
  <exec_depend>python3-yourdfpy-pip</exec_depend>
  <exec_depend>python3-lxml</exec_depend>
  <!-- collision checking: coal (the exact check; a Jazzy package, 3.0.3) and trimesh (mesh
       files, through rosdep's pip key) -->
  <exec_depend>coal</exec_depend>
  <exec_depend>python3-trimesh-pip</exec_depend>
  <!-- PyYAML: `blind-search-ik param set` reads values as YAML -->
  <exec_depend>python3-yaml</exec_depend>
  <!-- numba: the compiled kernels (2-3x faster solves). Optional in the code: without it, or
       with a numba older than core/search/backend.py's MIN_NUMBA, the numpy kernels run. -->
  <exec_depend>python3-numba</exec_depend>
  <!-- matplotlib: the heat maps of reach studies (blind-search-ik reach) -->
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- PyYAML: test_node_params.py reads and writes parameter files -->
  <test_depend>python3-yaml</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
