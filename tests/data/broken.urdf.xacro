<?xml version="1.0"?>
<!-- Uses a property that is never defined: xacro must fail. -->
<robot name="broken" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <link name="${undefined_property}"/>
</robot>
