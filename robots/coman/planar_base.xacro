<?xml version="1.0"?>
<!-- gbds: two prismatic joints standing in for walking (the paper's simulated floating base).
     base_x moves forward, base_y sideways, both world-aligned; the child link rides at `height`
     above the floor. Reusable for any robot: include this file and call the macro. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="planar_base" params="child height:=0 x_lower:=-1.5 x_upper:=1.5 y_lower:=-1.5 y_upper:=1.5 world:=world">
    <link name="${world}"/>
    <link name="base_x_link"/>
    <joint name="base_x" type="prismatic">
      <parent link="${world}"/>
      <child link="base_x_link"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="1 0 0"/>
      <limit lower="${x_lower}" upper="${x_upper}" effort="100" velocity="1.0"/>
    </joint>
    <joint name="base_y" type="prismatic">
      <parent link="base_x_link"/>
      <child link="${child}"/>
      <origin xyz="0 0 ${height}" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="${y_lower}" upper="${y_upper}" effort="100" velocity="1.0"/>
    </joint>
  </xacro:macro>
</robot>
