# Redundant closed chain: two IRp-6-like 6-DOF arms (a wrist yaw added) carry
# the same beam; 12 joints, 6 DOF. The beam is also tilted on the way, which
# the 5-DOF arms cannot do; the planner picks, among the many admissible
# paths, the one that tracks the desired path best, over the box.
name: beam_6dof
arms:
  - name: left
    robot: irp6_6dof
    base: {xyz_m: [0.0, 0.0, 0.0], rpy_deg: [0, 0, 0]}
    grasp: {xyz_m: [-0.5, 0.0, 0.0], R: [[1, 0, 0], [0, -1, 0], [0, 0, -1]]}
  - name: right
    robot: irp6_6dof
    base: {xyz_m: [2.0, 0.0, 0.0], rpy_deg: [0, 0, 180]}
    grasp: {xyz_m: [0.5, 0.0, 0.0], R: [[-1, 0, 0], [0, 1, 0], [0, 0, -1]]}
object:
  name: beam
  spheres:
    - {from_m: [-0.5, 0, 0], to_m: [0.5, 0, 0], count: 21, radius_m: 0.04}
obstacles:
  - box: {centre_m: [1.0, 0.0, 0.25], half_extents_m: [0.2, 0.15, 0.25]}
  - floor: {height_m: 0.0}
start:
  object: {xyz_m: [0.97, -0.40, 0.30], rpy_deg: [0, 0, 10]}
  guess_deg: [-30, 100, -130, 30, 0, 30, 30, 100, -130, 30, 0, -30]
goal:
  object: {xyz_m: [1.03, 0.42, 0.40], rpy_deg: [0, 10, -12]}
  guess_deg: [30, 100, -130, 30, 0, -30, -30, 100, -130, 30, 0, 30]
planner: {intervals: 25, margin_m: 0.005}
