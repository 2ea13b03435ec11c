# An object wider than the open gripper every way it can be held: that error alone, no follow-on
# "the place pose is out of reach".
name: too_wide
robot: mega6
tool:
  gripper: {open_width: 0.045, finger: [0.006, 0.012, 0.035], palm: [0.02, 0.06, 0.008]}
scene:
  - {id: table, box: [0.8, 0.9, 0.02], xyz: [0.2, 0, -0.012]}
objects:
  - {id: crate, box: [0.06, 0.06, 0.03], mass: 0.05, xyz: [0.22, 0.12, 0.016]}
tasks:
  - {pick: crate, place: {xyz: [0.18, -0.18, 0.016]}}
