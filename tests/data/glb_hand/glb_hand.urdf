<?xml version="1.0"?>
<!--
  BH4 dexterous hand (Beihang University, four fingers), kinematic model for bh4-teleop.
  Human-like proportions, slightly larger than a human hand. SI units (metres, radians).

  Palm frame (root link "palm", robot palm frame R), right hand:
    x  along the fingers (from the wrist toward the finger bases),
    y  toward the thumb side,
    z  out of the back of the hand (dorsal); the palm surface faces -z.
    Origin at the centre of the palm box.
  Palm: box 0.100 (x, length) x 0.100 (y, width) x 0.030 (z, thickness) m, centred at the origin.

  Every finger: <f>_abduction (about its base z, +-0.35 rad), then three flexion joints
  <f>_proximal, <f>_middle, <f>_distal about their y axis (positive flexion curls the finger
  toward the palm side, -0.1 .. 1.6 rad). <f>_distal mimics <f>_middle with multiplier 0.8
  (offset 0). Abduction and proximal joints share one origin. Links point along their x axis.
  Fixed tip link <f>_tip at the fingertip (end of the distal link).

  Finger bases (abduction joint origin in the palm frame, rpy) and link lengths
  proximal / middle / distal (m):
    thumb  base xyz (0 0.04 -0.02) rpy (-1.2 0 0.6)  lengths 0.045 / 0.035 / 0.030  (sum 0.110)
    index  base xyz (0.05 0.03 0) rpy (0 0 0)  lengths 0.050 / 0.035 / 0.028  (sum 0.113)
    middle base xyz (0.05 0 0) rpy (0 0 0)  lengths 0.055 / 0.038 / 0.028  (sum 0.121)
    ring   base xyz (0.05 -0.03 0) rpy (0 0 0)  lengths 0.050 / 0.035 / 0.026  (sum 0.111)
  The thumb sits below the palm (palm side) near the thumb edge, pointing forward and out,
  rolled by -1.2 rad so that its flexion brings it across under the palm to oppose the fingers.
  Link radii: proximal 0.010-0.011, middle 0.009-0.010, distal 0.008-0.009, tip sphere 0.008 m.
  Velocity limits: abduction 3 rad/s, flexion 5 rad/s. Effort: abduction 2, proximal 3,
  middle 2, distal 1 N m.
-->
<!-- The BH4 (urdf/bh4.urdf) renamed, its palm drawn from a binary glTF mesh (palm.glb,
     written by make_glb.py): the fixture of tests/browser/hand_title_glb.test.mjs. -->
<robot name="glb_test_hand">
  <material name="palm_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="finger_blue"><color rgba="0.20 0.40 0.75 1"/></material>
  <material name="joint_dark"><color rgba="0.15 0.15 0.18 1"/></material>
  <material name="tip_orange"><color rgba="0.95 0.55 0.15 1"/></material>

  <link name="palm">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="palm.glb"/></geometry>
      <material name="palm_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.03"/></geometry>
    </collision>
  </link>

  <link name="thumb_base">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01155"/></geometry>
      <material name="joint_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01155"/></geometry>
    </collision>
  </link>
  <joint name="thumb_abduction" type="revolute">
    <parent link="palm"/>
    <child link="thumb_base"/>
    <origin xyz="0 0.04 -0.02" rpy="-1.2 0 0.6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.35" upper="0.35" velocity="3" effort="2"/>
  </joint>
  <link name="thumb_proximal">
    <visual>
      <origin xyz="0.0225 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.011" length="0.045"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.0225 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.011" length="0.045"/></geometry>
    </collision>
  </link>
  <joint name="thumb_proximal" type="revolute">
    <parent link="thumb_base"/>
    <child link="thumb_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="3"/>
  </joint>
  <link name="thumb_middle">
    <visual>
      <origin xyz="0.0175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.035"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.0175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="thumb_middle" type="revolute">
    <parent link="thumb_proximal"/>
    <child link="thumb_middle"/>
    <origin xyz="0.045 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="2"/>
  </joint>
  <link name="thumb_distal">
    <visual>
      <origin xyz="0.015 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.03"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="thumb_distal" type="revolute">
    <parent link="thumb_middle"/>
    <child link="thumb_distal"/>
    <origin xyz="0.035 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="1"/>
    <mimic joint="thumb_middle" multiplier="0.8" offset="0"/>
  </joint>
  <link name="thumb_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
      <material name="tip_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="thumb_tip_joint" type="fixed">
    <parent link="thumb_distal"/>
    <child link="thumb_tip"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
  </joint>

  <link name="index_base">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0105"/></geometry>
      <material name="joint_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0105"/></geometry>
    </collision>
  </link>
  <joint name="index_abduction" type="revolute">
    <parent link="palm"/>
    <child link="index_base"/>
    <origin xyz="0.05 0.03 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.35" upper="0.35" velocity="3" effort="2"/>
  </joint>
  <link name="index_proximal">
    <visual>
      <origin xyz="0.025 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.05"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.025 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="index_proximal" type="revolute">
    <parent link="index_base"/>
    <child link="index_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="3"/>
  </joint>
  <link name="index_middle">
    <visual>
      <origin xyz="0.0175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.0175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="index_middle" type="revolute">
    <parent link="index_proximal"/>
    <child link="index_middle"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="2"/>
  </joint>
  <link name="index_distal">
    <visual>
      <origin xyz="0.014 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.028"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.014 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.028"/></geometry>
    </collision>
  </link>
  <joint name="index_distal" type="revolute">
    <parent link="index_middle"/>
    <child link="index_distal"/>
    <origin xyz="0.035 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="1"/>
    <mimic joint="index_middle" multiplier="0.8" offset="0"/>
  </joint>
  <link name="index_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
      <material name="tip_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="index_tip_joint" type="fixed">
    <parent link="index_distal"/>
    <child link="index_tip"/>
    <origin xyz="0.028 0 0" rpy="0 0 0"/>
  </joint>

  <link name="middle_base">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0105"/></geometry>
      <material name="joint_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0105"/></geometry>
    </collision>
  </link>
  <joint name="middle_abduction" type="revolute">
    <parent link="palm"/>
    <child link="middle_base"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.35" upper="0.35" velocity="3" effort="2"/>
  </joint>
  <link name="middle_proximal">
    <visual>
      <origin xyz="0.0275 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.055"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.0275 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.055"/></geometry>
    </collision>
  </link>
  <joint name="middle_proximal" type="revolute">
    <parent link="middle_base"/>
    <child link="middle_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="3"/>
  </joint>
  <link name="middle_middle">
    <visual>
      <origin xyz="0.019 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.038"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.019 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.038"/></geometry>
    </collision>
  </link>
  <joint name="middle_middle" type="revolute">
    <parent link="middle_proximal"/>
    <child link="middle_middle"/>
    <origin xyz="0.055 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="2"/>
  </joint>
  <link name="middle_distal">
    <visual>
      <origin xyz="0.014 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.028"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.014 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.028"/></geometry>
    </collision>
  </link>
  <joint name="middle_distal" type="revolute">
    <parent link="middle_middle"/>
    <child link="middle_distal"/>
    <origin xyz="0.038 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="1"/>
    <mimic joint="middle_middle" multiplier="0.8" offset="0"/>
  </joint>
  <link name="middle_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
      <material name="tip_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="middle_tip_joint" type="fixed">
    <parent link="middle_distal"/>
    <child link="middle_tip"/>
    <origin xyz="0.028 0 0" rpy="0 0 0"/>
  </joint>

  <link name="ring_base">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0105"/></geometry>
      <material name="joint_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0105"/></geometry>
    </collision>
  </link>
  <joint name="ring_abduction" type="revolute">
    <parent link="palm"/>
    <child link="ring_base"/>
    <origin xyz="0.05 -0.03 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.35" upper="0.35" velocity="3" effort="2"/>
  </joint>
  <link name="ring_proximal">
    <visual>
      <origin xyz="0.025 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.05"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.025 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.01" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="ring_proximal" type="revolute">
    <parent link="ring_base"/>
    <child link="ring_proximal"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="3"/>
  </joint>
  <link name="ring_middle">
    <visual>
      <origin xyz="0.0175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.0175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="ring_middle" type="revolute">
    <parent link="ring_proximal"/>
    <child link="ring_middle"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="2"/>
  </joint>
  <link name="ring_distal">
    <visual>
      <origin xyz="0.013 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.026"/></geometry>
      <material name="finger_blue"/>
    </visual>
    <collision>
      <origin xyz="0.013 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.026"/></geometry>
    </collision>
  </link>
  <joint name="ring_distal" type="revolute">
    <parent link="ring_middle"/>
    <child link="ring_distal"/>
    <origin xyz="0.035 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="1.6" velocity="5" effort="1"/>
    <mimic joint="ring_middle" multiplier="0.8" offset="0"/>
  </joint>
  <link name="ring_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
      <material name="tip_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="ring_tip_joint" type="fixed">
    <parent link="ring_distal"/>
    <child link="ring_tip"/>
    <origin xyz="0.026 0 0" rpy="0 0 0"/>
  </joint>
</robot>
