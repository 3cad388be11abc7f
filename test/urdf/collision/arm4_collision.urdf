<?xml version="1.0"?>
<!-- A 4-joint arm with primitive collision shapes, for the collision tests.
     Hand-known pairs: adjacent (base_link, sensor_mount), (base_link, link1), (link1, link2),
     (link2, cable), (link2, link3), (link3, link4), (link4, tool), (base_link, post),
     (base_link, camera); always touching (link1, sensor_mount) and (link1, cable). -->
<robot name="arm4_collision">
  <link name="world"/>
  <link name="base_link">
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.2 0.1"/></geometry></collision>
  </link>
  <joint name="world_base" type="fixed"><parent link="world"/><child link="base_link"/></joint>
  <link name="sensor_mount">
    <collision><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="sensor_fix" type="fixed"><parent link="base_link"/><child link="sensor_mount"/>
    <origin xyz="0 0 0.12"/></joint>
  <link name="post">
    <collision><origin xyz="0 0 0.4"/><geometry><box size="0.1 0.1 0.8"/></geometry></collision>
  </link>
  <joint name="post_fix" type="fixed"><parent link="base_link"/><child link="post"/>
    <origin xyz="-0.45 0 0"/></joint>
  <link name="pan"/>
  <joint name="pan_joint" type="revolute"><parent link="base_link"/><child link="pan"/>
    <origin xyz="0 0.4 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="camera">
    <collision><origin xyz="0.1 0 0"/><geometry><box size="0.1 0.05 0.05"/></geometry></collision>
  </link>
  <joint name="camera_fix" type="fixed"><parent link="pan"/><child link="camera"/></joint>
  <link name="link1">
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="1" velocity="1"/></joint>
  <link name="link2">
    <collision><origin xyz="0 0 0.2"/><geometry><box size="0.06 0.06 0.3"/></geometry></collision>
  </link>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="1" velocity="1"/></joint>
  <link name="cable">
    <collision><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <joint name="cable_fix" type="fixed"><parent link="link2"/><child link="cable"/></joint>
  <link name="link3">
    <collision><origin xyz="0 0 0.14"/><geometry><cylinder radius="0.03" length="0.2"/></geometry></collision>
  </link>
  <joint name="j3" type="revolute"><parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="link4">
    <collision><origin xyz="0 0 0.04"/><geometry><sphere radius="0.035"/></geometry></collision>
  </link>
  <joint name="j4" type="revolute"><parent link="link3"/><child link="link4"/>
    <origin xyz="0 0 0.25"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="1" velocity="1"/></joint>
  <link name="tool">
    <collision><origin xyz="0 0 0.03"/><geometry><box size="0.02 0.02 0.06"/></geometry></collision>
  </link>
  <joint name="tool_fix" type="fixed"><parent link="link4"/><child link="tool"/>
    <origin xyz="0 0 0.08"/></joint>
</robot>
