<?xml version="1.0"?>
<!-- A sphere (radius 0.05) moved by three prismatic joints: its centre is q in the base
     frame. A pillar sphere (radius 0.1) is fixed at (-0.5, 0, 0). -->
<robot name="probe">
  <link name="base"/>
  <link name="slide_x"/>
  <link name="slide_y"/>
  <link name="probe">
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <link name="pillar">
    <collision><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="x" type="prismatic"><parent link="base"/><child link="slide_x"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="y" type="prismatic"><parent link="slide_x"/><child link="slide_y"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="2" effort="1" velocity="1"/></joint>
  <joint name="z" type="prismatic"><parent link="slide_y"/><child link="probe"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="pillar_fix" type="fixed"><parent link="base"/><child link="pillar"/>
    <origin xyz="-0.5 0 0"/></joint>
</robot>
