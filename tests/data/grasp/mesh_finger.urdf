<?xml version="1.0"?>
<!-- A one-joint finger whose collision geometry is two meshes, for the collision mesh tests:
     pad_link: pad.stl (a 10 mm cube at x 20..30 mm) through package:// with scale 2, so a
     20 mm cube at x 40..60 mm, y and z -10..10 mm; side_link: cube.obj (a 40 mm cube about its
     origin) by a relative path, placed at y = 100 mm. -->
<robot name="mesh_finger">
  <link name="palm"/>
  <link name="pad_link">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://mesh_finger/pad.stl" scale="2 2 2"/></geometry>
    </collision>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="palm"/>
    <child link="pad_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="2" effort="1"/>
  </joint>
  <link name="side_link">
    <collision>
      <origin xyz="0 0.1 0" rpy="0 0 0"/>
      <geometry><mesh filename="cube.obj"/></geometry>
    </collision>
  </link>
  <joint name="side_joint" type="fixed">
    <parent link="pad_link"/>
    <child link="side_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
  <joint name="tip_joint" type="fixed">
    <parent link="pad_link"/>
    <child link="tip"/>
    <origin xyz="0.07 0 0" rpy="0 0 0"/>
  </joint>
</robot>
