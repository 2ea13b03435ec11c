<?xml version="1.0"?>
<!-- One joint; the joint_limits.yaml beside it has a list as a key (tests: exit 2 naming it). -->
<robot name="arm">
  <link name="base"/>
  <link name="arm"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
