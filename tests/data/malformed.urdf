<?xml version="1.0"?>
<robot name="broken">
  <link name="a">
</robot>
