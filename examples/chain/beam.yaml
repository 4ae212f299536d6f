# The seed's experiment (section 4.3.3): a rigid 1 m beam carried by two
# IRp-6-like 5-DOF arms facing each other; the closed chain has 4 DOF (the
# beam stays level: x, y, z, yaw). No obstacle but the floor; the collision
# model is each arm's capsules as spheres.
name: beam
arms:
  - name: left
    robot: irp6_5dof
    base: {xyz_m: [0.0, 0.0, 0.0], rpy_deg: [0, 0, 0]}
    grasp: {xyz_m: [-0.5, 0.0, 0.0], R: [[1, 0, 0], [0, -1, 0], [0, 0, -1]]}
  - name: right
    robot: irp6_5dof
    base: {xyz_m: [2.0, 0.0, 0.0], rpy_deg: [0, 0, 180]}
    grasp: {xyz_m: [0.5, 0.0, 0.0], R: [[-1, 0, 0], [0, 1, 0], [0, 0, -1]]}
object:
  name: beam
  spheres:
    - {from_m: [-0.5, 0, 0], to_m: [0.5, 0, 0], count: 21, radius_m: 0.04}
obstacles:
  - floor: {height_m: 0.0}
start:
  object: {xyz_m: [0.95, -0.35, 0.45], rpy_deg: [0, 0, 15]}
  guess_deg: [-30, 100, -130, 30, 30, 30, 100, -130, 30, -30]
goal:
  object: {xyz_m: [1.05, 0.30, 0.60], rpy_deg: [0, 0, -20]}
  guess_deg: [30, 100, -130, 30, -30, -30, 100, -130, 30, 30]
planner: {intervals: 25, margin_m: 0.005}
