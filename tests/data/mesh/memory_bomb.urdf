<?xml version="1.0"?>
<!-- One link whose collision mesh is memory_bomb.dae (tests: mesh loading, issue 30). -->
<robot name="memory_bomb">
  <link name="base"/>
  <link name="arm">
    <collision><geometry><mesh filename="memory_bomb.dae" scale="1 1 1"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
