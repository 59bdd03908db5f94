<?xml version="1.0"?>
<!-- A planar arm: 20 revolute joints about z, links of 0.05 m (1 m in all). -->
<robot name="planar20">
  <link name="base"/>
  <link name="link1">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link2">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link3">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link4">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link5">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link6">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link7">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link8">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j8" type="revolute">
    <parent link="link7"/>
    <child link="link8"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link9">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j9" type="revolute">
    <parent link="link8"/>
    <child link="link9"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link10">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j10" type="revolute">
    <parent link="link9"/>
    <child link="link10"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link11">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j11" type="revolute">
    <parent link="link10"/>
    <child link="link11"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link12">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j12" type="revolute">
    <parent link="link11"/>
    <child link="link12"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link13">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j13" type="revolute">
    <parent link="link12"/>
    <child link="link13"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link14">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j14" type="revolute">
    <parent link="link13"/>
    <child link="link14"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link15">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j15" type="revolute">
    <parent link="link14"/>
    <child link="link15"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link16">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j16" type="revolute">
    <parent link="link15"/>
    <child link="link16"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link17">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j17" type="revolute">
    <parent link="link16"/>
    <child link="link17"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link18">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j18" type="revolute">
    <parent link="link17"/>
    <child link="link18"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link19">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j19" type="revolute">
    <parent link="link18"/>
    <child link="link19"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="link20">
    <visual><origin xyz="0.025 0 0"/><geometry><box size="0.05 0.012 0.012"/></geometry></visual>
  </link>
  <joint name="j20" type="revolute">
    <parent link="link19"/>
    <child link="link20"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="1" velocity="1"/>
  </joint>
  <link name="tip"/>
  <joint name="tip_frame" type="fixed">
    <parent link="link20"/>
    <child link="tip"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
  </joint>
</robot>
