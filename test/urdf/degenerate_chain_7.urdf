<?xml version="1.0"?>
<!-- The known hard case (issue 12): a degenerate random 7-joint chain: parallel axes, no link
     offsets, a sliding mimic (j4) after a revolute joint. With the numba kernel the search used to
     stall at 2.3e-5 m against the 2e-5 m tolerance. -->
<robot name="random">
  <link name="link0"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>
  <link name="link5"/>
  <link name="link6"/>
  <link name="link7"/>
  <link name="link8"/>
  <link name="link9"/>
  <joint name="j0" type="fixed">
    <parent link="link0"/>
    <child link="link1"/>
  </joint>
  <joint name="j1" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="1 0 0"/>
    <limit lower="1" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j4" type="prismatic">
    <parent link="link4"/>
    <child link="link5"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2" upper="-1" effort="1" velocity="1"/>
    <mimic joint="j1" multiplier="-1"/>
  </joint>
  <joint name="j5" type="continuous">
    <parent link="link5"/>
    <child link="link6"/>
    <axis xyz="1 0 0"/>
  </joint>
  <joint name="j6" type="continuous">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0.125"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="j7" type="continuous">
    <parent link="link7"/>
    <child link="link8"/>
    <origin rpy="0 1 0"/>
    <axis xyz="1 0 0"/>
  </joint>
  <joint name="j8" type="continuous">
    <parent link="link8"/>
    <child link="link9"/>
    <origin rpy="0 0 1"/>
  </joint>
</robot>
