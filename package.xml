<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>blind_search_ik</name>
  <version>0.1.0</version>
  <description>
    Inverse kinematics for serial-link arms by Cubero's Blind Search method: a ROS-free
    numpy core and a ROS 2 node (PoseStamped targets in, JointState setpoints and an
    error flag out, live tuning through parameters).
  </description>
  <maintainer email="blind_search_ik@example.com">blind_search_ik maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- yourdfpy (URDF parsing) has no rosdep key: it is installed from PyPI
       (setup.py install_requires, or pip install yourdfpy). -->
  <exec_depend>python3-lxml</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
