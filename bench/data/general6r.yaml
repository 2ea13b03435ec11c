# A 6R arm with no pair of parallel and no pair of intersecting axes (every DH a and twist nonzero,
# offsets everywhere): outside armkit's closed forms and its 1-D search, solved for all solutions
# by `general_6r` (docs/ik.md). ik-bench --urdf bench/data/general6r.yaml --base base_link --tip flange
name: general6r
joints:
  - {a: 0.12, alpha: 1.1, d: 0.33, lower: -6.28, upper: 6.28, velocity: 3}
  - {a: 0.41, alpha: -0.45, d: 0.07, theta_offset: 0.3, lower: -2.6, upper: 2.6, velocity: 3}
  - {a: 0.09, alpha: 1.35, d: -0.05, lower: -3.1, upper: 3.1, velocity: 3}
  - {a: 0.06, alpha: -1.2, d: 0.36, lower: -3.1, upper: 3.1, velocity: 3}
  - {a: 0.05, alpha: 0.9, d: 0.04, theta_offset: -0.2, lower: -2.4, upper: 2.4, velocity: 3}
  - {a: 0.03, alpha: 0.4, d: 0.11, lower: -6.28, upper: 6.28, velocity: 3}
