<?xml version="1.0"?>
<!-- A three-finger test hand (written for bh4-teleop's tests) whose two wrist joints lie on
     every finger's chain, like the Shadow hand's WRJ1/WRJ2. Fingers point along +x. -->
<robot name="wrist_test_hand">
  <link name="forearm"/><link name="wrist"/><link name="palm"/>
  <link name="thumb_l0"/><link name="thumb_l1"/><link name="thumb_l2"/><link name="thumb_tip"/>
  <link name="index_l0"/><link name="index_l1"/><link name="index_l2"/><link name="index_tip"/>
  <link name="middle_l0"/><link name="middle_l1"/><link name="middle_l2"/><link name="middle_tip"/>
  <joint name="wrist_flex" type="revolute"><parent link="forearm"/><child link="wrist"/>
    <axis xyz="0 1 0"/><limit lower="-0.5" upper="0.5" velocity="2" effort="1"/></joint>
  <joint name="wrist_dev" type="revolute"><parent link="wrist"/><child link="palm"/>
    <origin xyz="0.02 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="0.3" velocity="2" effort="1"/></joint>
  <joint name="thumb_j0" type="revolute"><parent link="palm"/><child link="thumb_l0"/>
    <origin xyz="0.03 0.03 -0.01"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" velocity="2" effort="1"/></joint>
  <joint name="thumb_j1" type="revolute"><parent link="thumb_l0"/><child link="thumb_l1"/>
    <origin xyz="0 0.01 0"/><axis xyz="0 0 -1"/>
    <limit lower="-0.5" upper="1.5" velocity="2" effort="1"/></joint>
  <joint name="thumb_j2" type="revolute"><parent link="thumb_l1"/><child link="thumb_l2"/>
    <origin xyz="0.04 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="1.5" velocity="2" effort="1"/></joint>
  <joint name="thumb_tip_joint" type="fixed"><parent link="thumb_l2"/><child link="thumb_tip"/>
    <origin xyz="0.03 0 0"/></joint>
  <joint name="index_j0" type="revolute"><parent link="palm"/><child link="index_l0"/>
    <origin xyz="0.09 0.02 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="0.3" velocity="2" effort="1"/></joint>
  <joint name="index_j1" type="revolute"><parent link="index_l0"/><child link="index_l1"/>
    <axis xyz="0 1 0"/><limit lower="-0.2" upper="1.6" velocity="2" effort="1"/></joint>
  <joint name="index_j2" type="revolute"><parent link="index_l1"/><child link="index_l2"/>
    <origin xyz="0.045 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="1.7" velocity="2" effort="1"/></joint>
  <joint name="index_tip_joint" type="fixed"><parent link="index_l2"/><child link="index_tip"/>
    <origin xyz="0.035 0 0"/></joint>
  <joint name="middle_j0" type="revolute"><parent link="palm"/><child link="middle_l0"/>
    <origin xyz="0.095 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="0.3" velocity="2" effort="1"/></joint>
  <joint name="middle_j1" type="revolute"><parent link="middle_l0"/><child link="middle_l1"/>
    <axis xyz="0 1 0"/><limit lower="-0.2" upper="1.6" velocity="2" effort="1"/></joint>
  <joint name="middle_j2" type="revolute"><parent link="middle_l1"/><child link="middle_l2"/>
    <origin xyz="0.05 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="1.7" velocity="2" effort="1"/></joint>
  <joint name="middle_tip_joint" type="fixed"><parent link="middle_l2"/><child link="middle_tip"/>
    <origin xyz="0.035 0 0"/></joint>
</robot>
