<?xml version="1.0"?>
<!-- A planar two-link finger for the link stop tests: both joints turn about z, links point
     along x. link_1: 50 mm, collision box 50 x 10 x 10 mm centred on it; link_2: 40 mm, box
     40 x 10 x 10 mm; tip: a 5 mm ball at the end of link_2. -->
<robot name="planar_finger">
  <link name="palm"/>
  <link name="link_1">
    <collision>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.01 0.01"/></geometry>
    </collision>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="palm"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" velocity="2" effort="1"/>
  </joint>
  <link name="link_2">
    <collision>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.01 0.01"/></geometry>
    </collision>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" velocity="2" effort="1"/>
  </joint>
  <link name="tip">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.005"/></geometry>
    </collision>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link_2"/>
    <child link="tip"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/>
  </joint>
</robot>
