<?xml version="1.0"?>
<!-- gbds' model of COMAN (IIT's compliant humanoid): torso and right arm on the paper's planar
     base, 9 moving joints in the paper's order (base_x, base_y, WaistLat, WaistSag, WaistYaw,
     RShSag, RShLat, RShYaw, RElbj). Kinematic numbers are those of IIT's BSD-licensed coman_urdf;
     geometry is simple primitives sized to the links. The forearm and wrist joints are real
     revolute joints that gbds locks at 0 unless asked for them. Every primitive is also the link's
     collision geometry (docs/collisions.md).
     Arguments: base_range [m] (half-width of both base joints), waist_height [m] above the floor. -->
<robot name="coman" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="base_range" default="1.5"/>
  <xacro:arg name="waist_height" default="0.52"/>
  <xacro:property name="base_range" value="$(arg base_range)"/>
  <xacro:include filename="planar_base.xacro"/>

  <xacro:property name="cos_20" value="0.93969262078"/>
  <xacro:property name="sin_20" value="0.34202014332"/>

  <material name="shell"><color rgba="0.85 0.85 0.88 1"/></material>
  <material name="joint"><color rgba="0.25 0.25 0.3 1"/></material>
  <material name="hand"><color rgba="0.9 0.45 0.1 1"/></material>

  <!-- One primitive of a link, drawn and collided alike: the collision geometry is the visual one
       (boxes, spheres, cylinders: urdfdom has no capsule). -->
  <xacro:macro name="part" params="xyz rpy:='0 0 0' material *geometry">
    <visual>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <geometry><xacro:insert_block name="geometry"/></geometry>
      <material name="${material}"/>
    </visual>
    <collision>
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <geometry><xacro:insert_block name="geometry"/></geometry>
    </collision>
  </xacro:macro>

  <!-- A revolute joint with a massless child link: kinematics is all gbds needs. -->
  <xacro:macro name="revolute" params="name parent child xyz axis lower upper effort:=50">
    <joint name="${name}" type="revolute">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="${xyz}" rpy="0 0 0"/>
      <axis xyz="${axis}"/>
      <limit lower="${lower}" upper="${upper}" effort="${effort}" velocity="4.0"/>
    </joint>
  </xacro:macro>

  <xacro:planar_base child="Waist" height="$(arg waist_height)"
      x_lower="${-base_range}" x_upper="${base_range}" y_lower="${-base_range}" y_upper="${base_range}"/>

  <!-- Pelvis and stylised legs down to the floor (the legs are replaced by the planar base). -->
  <link name="Waist">
    <xacro:part xyz="-0.02 0 0.03" material="shell"><box size="0.12 0.2 0.08"/></xacro:part>
    <xacro:part xyz="-0.01 0.06 -0.25" material="shell"><cylinder radius="0.035" length="0.46"/></xacro:part>
    <xacro:part xyz="-0.01 -0.06 -0.25" material="shell"><cylinder radius="0.035" length="0.46"/></xacro:part>
    <xacro:part xyz="0.02 0.06 -0.5" material="joint"><box size="0.16 0.08 0.03"/></xacro:part>
    <xacro:part xyz="0.02 -0.06 -0.5" material="joint"><box size="0.16 0.08 0.03"/></xacro:part>
  </link>

  <link name="DWL">
    <xacro:part xyz="0 0 0" material="joint"><sphere radius="0.04"/></xacro:part>
  </link>
  <xacro:revolute name="WaistLat" parent="Waist" child="DWL" xyz="0.020281504 0 0.11912053"
      axis="${cos_20} 0 ${sin_20}" lower="-0.5236" upper="0.5235"/>

  <link name="DWS"/>
  <xacro:revolute name="WaistSag" parent="DWL" child="DWS" xyz="0 0 0" axis="0 1 0"
      lower="-0.3491" upper="0.8727"/>

  <!-- Chest, head and a resting left arm: all carried by the torso link. -->
  <link name="DWYTorso">
    <xacro:part xyz="-0.02 0 0.11" material="shell"><box size="0.14 0.22 0.2"/></xacro:part>
    <xacro:part xyz="-0.015 0 0.195" material="joint"><cylinder radius="0.03" length="0.05"/></xacro:part>
    <xacro:part xyz="-0.005 0 0.275" material="shell"><sphere radius="0.075"/></xacro:part>
    <xacro:part xyz="0.05 0 0.285" material="joint"><box size="0.02 0.11 0.04"/></xacro:part>
    <xacro:part xyz="-0.015 0.156 0.158" material="joint"><sphere radius="0.04"/></xacro:part>
    <xacro:part xyz="-0.015 0.165 0.02" material="shell"><cylinder radius="0.03" length="0.25"/></xacro:part>
    <xacro:part xyz="-0.015 0.165 -0.17" material="shell"><cylinder radius="0.025" length="0.2"/></xacro:part>
  </link>
  <xacro:revolute name="WaistYaw" parent="DWS" child="DWYTorso" xyz="0 0 0.04749999" axis="0 0 1"
      lower="-1.3963" upper="1.3962"/>

  <link name="RShp">
    <xacro:part xyz="0 -0.04 0" rpy="1.5708 0 0" material="joint"><cylinder radius="0.035" length="0.07"/></xacro:part>
  </link>
  <xacro:revolute name="RShSag" parent="DWYTorso" child="RShp" xyz="-0.014976504 -0.0825 0.15770847"
      axis="0 1 0" lower="-3.4034" upper="1.6581"/>

  <link name="RShr">
    <xacro:part xyz="0 0 0" material="joint"><sphere radius="0.04"/></xacro:part>
  </link>
  <xacro:revolute name="RShLat" parent="RShp" child="RShr" xyz="0 -0.0733 0" axis="1 0 0"
      lower="-2.094" upper="0.31415"/>

  <link name="RShy">
    <xacro:part xyz="0.0075 0 -0.09" material="shell"><cylinder radius="0.03" length="0.15"/></xacro:part>
  </link>
  <xacro:revolute name="RShYaw" parent="RShr" child="RShy" xyz="0 0 -0.04480847" axis="0 0 1"
      lower="-1.5708" upper="1.5708"/>

  <link name="RElb">
    <xacro:part xyz="0 0 0" rpy="1.5708 0 0" material="joint"><cylinder radius="0.032" length="0.07"/></xacro:part>
    <xacro:part xyz="-0.015 0 -0.06" material="shell"><cylinder radius="0.027" length="0.1"/></xacro:part>
  </link>
  <xacro:revolute name="RElbj" parent="RShy" child="RElb" xyz="0.015 0 -0.13519153" axis="0 1 0"
      lower="-2.3562" upper="0"/>

  <link name="RForearm">
    <xacro:part xyz="0 0 -0.045" material="shell"><cylinder radius="0.025" length="0.08"/></xacro:part>
  </link>
  <xacro:revolute name="RForearmPlate" parent="RElb" child="RForearm" xyz="-0.015 0 -0.1078"
      axis="0 0 1" lower="-1.5708" upper="1.5708" effort="5"/>

  <link name="RWrMot2">
    <xacro:part xyz="0 0 0" material="joint"><sphere radius="0.025"/></xacro:part>
  </link>
  <xacro:revolute name="RWrj1" parent="RForearm" child="RWrMot2" xyz="0 0 -0.08688" axis="0 1 0"
      lower="-0.524" upper="0.524" effort="5"/>

  <link name="RWrMot3">
    <xacro:part xyz="0 0 -0.045" material="hand"><box size="0.05 0.025 0.07"/></xacro:part>
  </link>
  <xacro:revolute name="RWrj2" parent="RWrMot2" child="RWrMot3" xyz="0 0 0" axis="1 0 0"
      lower="-1.395" upper="0.785375" effort="5"/>

  <!-- End-effector frames: the wrist centre and the soft hand's frame 7 cm below it. -->
  <link name="wrist"/>
  <joint name="wrist_frame" type="fixed">
    <parent link="RWrMot3"/>
    <child link="wrist"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="hand"/>
  <joint name="hand_frame" type="fixed">
    <parent link="RWrMot3"/>
    <child link="hand"/>
    <origin xyz="0 0 -0.07" rpy="0 0 0"/>
  </joint>
</robot>
