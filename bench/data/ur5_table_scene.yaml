# A UR-style arm mounted on a table, for `armkit ik-bench --scene` (the collision-aware IK track):
# the table top 2 mm under the base, a crate and a shelf post on it. MoveIt planning-scene YAML,
# shape poses in the world (base_link) frame, quaternions [x, y, z, w].
name: ur5_table
robot_model_name: ur5_robot
world:
  collision_objects:
    - id: table
      header:
        frame_id: base_link
      primitives:
        - type: box
          dimensions: [1.6, 1.2, 0.04]
      primitive_poses:
        - position: [0.2, 0.0, -0.022]
          orientation: [0, 0, 0, 1]
    - id: crate
      primitives:
        - type: box
          dimensions: [0.25, 0.3, 0.2]
      primitive_poses:
        - position: [0.5, 0.3, 0.1]
          orientation: [0, 0, 0.19509032201612825, 0.9807852804032304]
    - id: post
      primitives:
        - type: cylinder
          dimensions: [0.8, 0.04]
      primitive_poses:
        - position: [-0.35, -0.4, 0.4]
          orientation: [0, 0, 0, 1]
allowed_collision_matrix:
  entry_names: [base_link, table]
  entry_values:
    - [false, true]
    - [true, false]
