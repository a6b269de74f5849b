<?xml version="1.0"?>
<!-- A two-finger test hand (written for bh4-teleop's tests): the index's second joint mimics
     its first with multiplier 1.5, so the leader's own range [0, 1.5] would take the follower
     to 2.25 rad, past its 1.2 rad limit; the follower is also slower (1 rad/s vs 2 rad/s). -->
<robot name="mimic_test_hand">
  <link name="palm"/>
  <link name="thumb_l1"/><link name="thumb_tip"/>
  <link name="index_l1"/><link name="index_l2"/><link name="index_tip"/>
  <joint name="thumb_j1" type="revolute"><parent link="palm"/><child link="thumb_l1"/>
    <origin xyz="0.02 0.04 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="2" effort="1"/></joint>
  <joint name="thumb_tip_joint" type="fixed"><parent link="thumb_l1"/><child link="thumb_tip"/>
    <origin xyz="0.04 0 0"/></joint>
  <joint name="index_j1" type="revolute"><parent link="palm"/><child link="index_l1"/>
    <origin xyz="0.03 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="1.5" velocity="2" effort="1"/></joint>
  <joint name="index_j2" type="revolute"><parent link="index_l1"/><child link="index_l2"/>
    <origin xyz="0.05 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="1.2" velocity="1" effort="1"/>
    <mimic joint="index_j1" multiplier="1.5" offset="0"/></joint>
  <joint name="index_tip_joint" type="fixed"><parent link="index_l2"/><child link="index_tip"/>
    <origin xyz="0.04 0 0"/></joint>
</robot>
