<?xml version="1.0"?>
<!-- A joint whose child link does not exist: gbds must name the joint and the link. -->
<robot name="missing_link">
  <link name="base"/>
  <link name="arm"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="arm"/>
    <child link="forearm"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
