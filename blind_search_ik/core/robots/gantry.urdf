<?xml version="1.0"?>
<!-- 6-DOF gantry: sliding x, y, z axes, then a yaw-pitch-roll (z, y, x) wrist with small offsets. -->
<robot name="gantry">
  <link name="gantry_base"/>
  <link name="rail"/>
  <link name="x_carriage"/>
  <link name="y_carriage"/>
  <link name="quill"/>
  <link name="wrist_yaw_link"/>
  <link name="wrist_pitch_link"/>
  <link name="wrist_roll_link"/>
  <link name="tool"/>
  <joint name="rail_mount" type="fixed">
    <parent link="gantry_base"/>
    <child link="rail"/>
    <origin xyz="0.1 0.05 1.2" rpy="0 0 0"/>
  </joint>
  <joint name="x_slide" type="prismatic">
    <parent link="rail"/>
    <child link="x_carriage"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.0" effort="500" velocity="0.5"/>
  </joint>
  <joint name="y_slide" type="prismatic">
    <parent link="x_carriage"/>
    <child link="y_carriage"/>
    <origin xyz="0.06 0.02 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.8" effort="500" velocity="0.5"/>
  </joint>
  <joint name="z_slide" type="prismatic">
    <parent link="y_carriage"/>
    <child link="quill"/>
    <origin xyz="0.03 0.04 -0.1" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.0" upper="0.5" effort="500" velocity="0.3"/>
  </joint>
  <joint name="wrist_yaw" type="revolute">
    <parent link="quill"/>
    <child link="wrist_yaw_link"/>
    <origin xyz="0 0 -0.15" rpy="3.141592653589793 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50" velocity="2.0"/>
  </joint>
  <joint name="wrist_pitch" type="revolute">
    <parent link="wrist_yaw_link"/>
    <child link="wrist_pitch_link"/>
    <origin xyz="0.02 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="2.0"/>
  </joint>
  <joint name="wrist_roll" type="revolute">
    <parent link="wrist_pitch_link"/>
    <child link="wrist_roll_link"/>
    <origin xyz="0.05 0 0.01" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="20" velocity="3.0"/>
  </joint>
  <joint name="tool_fixed" type="fixed">
    <parent link="wrist_roll_link"/>
    <child link="tool"/>
    <origin xyz="0.08 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
</robot>
