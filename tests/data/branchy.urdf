<?xml version="1.0"?>
<!-- Two fingers of equal length on a continuous wrist; finger_b mimics finger_a. -->
<robot name="branchy">
  <link name="base"/>
  <link name="palm"/>
  <link name="finger_a"/>
  <link name="finger_b"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="palm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="palm"/><child link="finger_a"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
  </joint>
  <joint name="finger" type="revolute">
    <parent link="palm"/><child link="finger_b"/>
    <origin xyz="0.3 0.02 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="shoulder" multiplier="1" offset="0"/>
  </joint>
  <link name="tip_a"/>
  <joint name="tip_a_frame" type="fixed">
    <parent link="finger_a"/><child link="tip_a"/><origin xyz="0 0.1 0.05" rpy="0 0 0"/>
  </joint>
  <link name="tip_b"/>
  <joint name="tip_b_frame" type="fixed">
    <parent link="finger_b"/><child link="tip_b"/><origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
