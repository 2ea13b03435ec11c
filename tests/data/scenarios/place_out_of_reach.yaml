# A place pose a metre away from a 0.3 m arm.
name: place_out_of_reach
robot: mega6
tool:
  gripper: {open_width: 0.045, finger: [0.006, 0.012, 0.035], palm: [0.02, 0.06, 0.008]}
scene:
  - {id: table, box: [2.4, 2.4, 0.02], xyz: [0.2, 0, -0.012]}
objects:
  - {id: cube_red, box: [0.025, 0.025, 0.025], mass: 0.02, xyz: [0.22, 0.12, 0.0125]}
tasks:
  - {pick: cube_red, place: {xyz: [1.0, 0.0, 0.0125]}}
