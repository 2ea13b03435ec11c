# A scenario with three mistakes; `armkit plan --check` reports all of them.
name: bad
robot: mega6
tool:
  gripper: {open_width: 0.045, colour: red}
scene:
  - {id: table, box: [0.8, 0.9, 0.02], xyz: [0.2, 0, -0.012]}
  - {id: post, cylinder: [0.01, 0.1], xyz: [0.2, -1e400, 0.05]}
objects:
  - {id: part, box: [0.02, 0.02, 0.03], mass: 0.01, xyz: [0.2, 0.15, 0.015]}
tasks:
  - {pick: gear, place: {xyz: [0.2, -0.15, 0.015]}}
