<?xml version="1.0"?>
<!-- One link whose collision mesh is nan_vertex.dae (tests: mesh loading, issue 30). -->
<robot name="nan_vertex">
  <link name="base"/>
  <link name="arm">
    <collision><geometry><mesh filename="nan_vertex.dae" scale="1 1 1"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
