world:
  collision_objects:
    - id: shelf
      primitives:
        - type: box
          dimensions: [0.5, -0.2, 0.3]
      primitive_poses:
        - position: [0.5, 0, 0.2]
          orientation: [0, 0, 0, 1]
