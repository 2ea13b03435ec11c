# UR5 (from the shared robots, referenced through ${ARMKIT_SHARED_DIR}, never copied): two boxes moved on a table.
# Skipped by the tests when ../shared is absent.
name: ur5_pick_place
robot: {file: "${ARMKIT_SHARED_DIR}/robots/ur5/ur5.urdf", tip: tool0}
tool:
  tcp: {xyz: [0, 0, 0.09]}
  gripper: {open_width: 0.07, finger: [0.01, 0.02, 0.06], palm: [0.03, 0.11, 0.02]}
scene:
  - {id: table, box: [1.2, 1.4, 0.04], xyz: [0.3, 0, -0.022]}
  - {id: divider, box: [0.3, 0.02, 0.12], xyz: [0.5, 0.0, 0.06]}
objects:
  - {id: box_a, box: [0.05, 0.05, 0.06], mass: 0.3, xyz: [0.45, 0.25, 0.03]}
  - {id: box_b, box: [0.04, 0.04, 0.08], mass: 0.2, xyz: [0.55, 0.18, 0.04], rpy: [0, 0, 0.5]}
tasks:
  - {pick: box_a, place: {xyz: [0.45, -0.25, 0.03]}}
  - {pick: box_b, place: {region: {xyz: [0.55, -0.2, 0.04], size: [0.1, 0.1, 0]}}}
grasp: {strategy: top_down, approach: 0.08, lift: 0.15, retreat: 0.08}
start: [0, -1.57, 1.57, -1.57, -1.57, 0]
limits: {velocity_scaling: 0.5, acceleration_scaling: 0.5}
seed: 11
