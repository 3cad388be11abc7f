<?xml version="1.0"?>
<!-- Test fixture: every supported joint type in one chain, plus mimic joints and side branches. -->
<robot name="mimic_arm">
  <link name="world"/>
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l2b"/>
  <link name="l3"/>
  <link name="l4"/>
  <link name="l5"/>
  <link name="l6"/>
  <link name="tip"/>
  <link name="side"/>
  <link name="side_mimic"/>
  <!-- no floating joint here: yourdfpy 0.0.60 mis-indexes mimic leaders after one -->
  <joint name="world_mount" type="fixed">
    <parent link="world"/>
    <child link="base"/>
    <origin xyz="1 2 3" rpy="0.1 0.2 0.3"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.25"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="1.5"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0.1 0.02 0.3" rpy="0.4 -0.2 0.1"/>
    <axis xyz="0 1 0"/>
    <limit effort="10" velocity="2.5"/>
  </joint>
  <joint name="l2_fixed" type="fixed">
    <parent link="l2"/>
    <child link="l2b"/>
    <origin xyz="0.05 0 0.1" rpy="0 0.3 0"/>
  </joint>
  <!-- follows elbow: value = -0.5 * elbow + 0.2 -->
  <joint name="elbow_mimic" type="revolute">
    <parent link="l2b"/>
    <child link="l3"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/>
    <mimic joint="elbow" multiplier="-0.5" offset="0.2"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="l3"/>
    <child link="l4"/>
    <origin xyz="0 0.1 0" rpy="0.5 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.3" effort="10" velocity="0.2"/>
  </joint>
  <!-- a sliding mimic of the slide: value = 2 * slide - 0.05 -->
  <joint name="slide_mimic" type="prismatic">
    <parent link="l4"/>
    <child link="l5"/>
    <origin xyz="0.03 0 0.04" rpy="0 0 -0.7"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="0.4"/>
    <mimic joint="slide" multiplier="2" offset="-0.05"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="l5"/>
    <child link="l6"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.8" effort="10" velocity="3"/>
  </joint>
  <joint name="tip_fixed" type="fixed">
    <parent link="l6"/>
    <child link="tip"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
  </joint>
  <!-- side branch: not in the chain base -> tip -->
  <joint name="side_joint" type="revolute">
    <parent link="l2"/>
    <child link="side"/>
    <origin xyz="0 0.2 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <joint name="side_mimic_joint" type="revolute">
    <parent link="side"/>
    <child link="side_mimic"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
    <mimic joint="side_joint" multiplier="-1"/>
  </joint>
</robot>
