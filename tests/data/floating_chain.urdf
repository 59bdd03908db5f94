<?xml version="1.0"?>
<!-- A floating joint on the chain to the tip, then one revolute joint: the default chain is refused. -->
<robot name="floating_arm">
  <link name="world"/>
  <link name="base"/>
  <link name="arm"/>
  <link name="tip"/>
  <joint name="free" type="floating">
    <parent link="world"/>
    <child link="base"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="tip_frame" type="fixed">
    <parent link="arm"/>
    <child link="tip"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
</robot>
