<?xml version="1.0"?>
<!-- 12-joint snake: revolute joints with axes alternating z and y, 0.08 m links, limits +-1.5 rad. -->
<robot name="snake12">
  <link name="snake_base"/>
  <link name="snake_mount"/>
  <link name="snake_link1"/>
  <link name="snake_link2"/>
  <link name="snake_link3"/>
  <link name="snake_link4"/>
  <link name="snake_link5"/>
  <link name="snake_link6"/>
  <link name="snake_link7"/>
  <link name="snake_link8"/>
  <link name="snake_link9"/>
  <link name="snake_link10"/>
  <link name="snake_link11"/>
  <link name="snake_link12"/>
  <link name="snake_tip"/>
  <joint name="snake_mount_fixed" type="fixed">
    <parent link="snake_base"/>
    <child link="snake_mount"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
  <joint name="snake_joint1" type="revolute">
    <parent link="snake_mount"/>
    <child link="snake_link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_joint2" type="revolute">
    <parent link="snake_link1"/>
    <child link="snake_link2"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_joint3" type="revolute">
    <parent link="snake_link2"/>
    <child link="snake_link3"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_joint4" type="revolute">
    <parent link="snake_link3"/>
    <child link="snake_link4"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_joint5" type="revolute">
    <parent link="snake_link4"/>
    <child link="snake_link5"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_joint6" type="revolute">
    <parent link="snake_link5"/>
    <child link="snake_link6"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_joint7" type="revolute">
    <parent link="snake_link6"/>
    <child link="snake_link7"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_joint8" type="revolute">
    <parent link="snake_link7"/>
    <child link="snake_link8"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_joint9" type="revolute">
    <parent link="snake_link8"/>
    <child link="snake_link9"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_joint10" type="revolute">
    <parent link="snake_link9"/>
    <child link="snake_link10"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_joint11" type="revolute">
    <parent link="snake_link10"/>
    <child link="snake_link11"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_joint12" type="revolute">
    <parent link="snake_link11"/>
    <child link="snake_link12"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <joint name="snake_tip_fixed" type="fixed">
    <parent link="snake_link12"/>
    <child link="snake_tip"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
</robot>
