# Franka Panda (from the shared robots, referenced through ${ARMKIT_SHARED_DIR}): its own hand and open fingers as the
# gripper's frame, armkit's finger boxes inside them. Skipped by the tests when ../shared is absent.
name: panda_pick_place
robot: {file: "${ARMKIT_SHARED_DIR}/robots/franka_panda/fer_with_hand.urdf", tip: fer_hand_tcp}
tool:
  gripper:
    open_width: 0.07
    finger: [0.008, 0.018, 0.04]
    touch_links: [fer_hand, fer_leftfinger, fer_rightfinger]
scene:
  - {id: table, box: [1.2, 1.4, 0.04], xyz: [0.4, 0, -0.022]}
objects:
  - {id: can, cylinder: [0.025, 0.09], mass: 0.25, xyz: [0.5, 0.2, 0.045]}
  - {id: block, box: [0.04, 0.06, 0.05], mass: 0.2, xyz: [0.45, -0.05, 0.025]}
tasks:
  - {pick: can, place: {xyz: [0.45, -0.3, 0.045]}}
  - {pick: block, place: {xyz: [0.6, 0.1, 0.025], rpy: [0, 0, 1.0]}}
grasp: {strategy: top_down, approach: 0.08, lift: 0.12, retreat: 0.08}
start: [0, -0.785, 0, -2.356, 0, 1.571, 0.785, 0.04]
limits: {velocity_scaling: 0.5, acceleration_scaling: 0.5}
seed: 12
