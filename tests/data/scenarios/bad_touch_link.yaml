# A touch link the robot lacks, reported at its own line (12), not at `robot:`.
name: bad_touch_link
robot:
  file: mega6
  tip: tool0
tool:
  gripper:
    open_width: 0.045
    finger: [0.006, 0.012, 0.035]
    touch_links:
      - link_6
      - palm_link_typo
scene:
  - {id: table, box: [0.8, 0.9, 0.02], xyz: [0.2, 0, -0.012]}
objects:
  - {id: cube_red, box: [0.025, 0.025, 0.025], mass: 0.02, xyz: [0.22, 0.12, 0.0125]}
tasks:
  - {pick: cube_red, place: {xyz: [0.18, -0.18, 0.0125]}}
