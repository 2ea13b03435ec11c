# scenarios/mega6/pick_place.yaml with a list as a mapping key (tests: exit 2 naming the line).
name: mega6_pick_place
robot: {file: mega6, tip: tool0}
tool:
  tcp: {xyz: [0, 0, 0]}
  gripper: {open_width: 0.045, closed_width: 0.0, finger: [0.006, 0.012, 0.035], palm: [0.02, 0.06, 0.008]}
scene:
  - {id: table, box: [0.8, 0.9, 0.02], xyz: [0.2, 0, -0.012]}
objects:
  - {id: red_cube, box: [0.025, 0.025, 0.025], mass: 0.02, xyz: [0.22, 0.12, 0.0125]}
  - {id: blue_cube, box: [0.025, 0.025, 0.025], mass: 0.02, xyz: [0.26, -0.06, 0.0125], rpy: [0, 0, 0.4]}
tasks:
  - {pick: red_cube, place: {xyz: [0.18, -0.18, 0.0125]}}
  - {pick: blue_cube, place: {xyz: [0.27, 0.15, 0.0125], rpy: [0, 0, 0.5]}}
grasp: {strategy: top_down, approach: 0.05, lift: 0.05, retreat: 0.05}
planner: {name: armkit, time_limit: 1.0, resolution: 0.01}
limits: {velocity_scaling: 0.5, acceleration_scaling: 0.5}
seed: 1
[a, b]: 1
