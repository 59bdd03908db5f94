<?xml version="1.0"?>
<!-- Two links named "arm": gbds must name the link. -->
<robot name="duplicate_link">
  <link name="base"/>
  <link name="arm"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="arm"/>
</robot>
