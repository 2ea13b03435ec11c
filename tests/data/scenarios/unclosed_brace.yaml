# A flow mapping left open on line 8: the error is at line 8, not at the line after it.
name: unclosed_brace
robot: mega6
tool:
  gripper: {open_width: 0.045, finger: [0.006, 0.012, 0.035], palm: [0.02, 0.06, 0.008]}
scene:
  - {id: table, box: [0.8, 0.9, 0.02], xyz: [0.2, 0, -0.012]}
objects:
  - {id: cube_red, box: [0.025, 0.025, 0.025], mass: 0.02, xyz: [0.22, 0.12, 0.0125]
tasks:
  - {pick: cube_red, place: {xyz: [0.18, -0.18, 0.0125]}}
