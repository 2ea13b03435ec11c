<?xml version="1.0"?>
<!-- A robot whose collision mesh is not a mesh (tests: `model check` must read it). -->
<robot name="junk_mesh">
  <link name="base"/>
  <link name="arm">
    <collision><geometry><mesh filename="junk_mesh.stl"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
