# The closed-chain reference scenario beam_over_box: two IRp-6-like 5-DOF arms,
# bases 2 m apart facing each other, carry a 1 m beam sideways (-y to +y) over
# a 0.4 x 0.3 x 0.5 m box; the straight desired path runs through the box.
# Converted from the reference data set (dual5dof_beam_box_v1): same DH
# geometry (robot irp6_5dof), same sphere model, same start and goal joints.
name: beam_over_box
arms:
  - name: left
    robot: irp6_5dof
    base: {xyz_m: [0.0, 0.0, 0.0], rpy_deg: [0, 0, 0]}
    grasp: {xyz_m: [-0.5, 0.0, 0.0], R: [[1, 0, 0], [0, -1, 0], [0, 0, -1]]}
    spheres:          # the reference collision model: 4 + 5 + 3 spheres
      - {body: upper_arm, from_m: [0, 0, 0], to_m: [0.455, 0, 0], count: 4, radius_m: 0.06}
      - {body: forearm, from_m: [0, 0, 0], to_m: [0.67, 0, 0], count: 5, radius_m: 0.05}
      - {body: gripper, from_m: [0, 0, 0], to_m: [0, 0, 0.25], count: 3, radius_m: 0.04}
  - name: right
    robot: irp6_5dof
    base: {xyz_m: [2.0, 0.0, 0.0], rpy_deg: [0, 0, 180]}
    grasp: {xyz_m: [0.5, 0.0, 0.0], R: [[-1, 0, 0], [0, 1, 0], [0, 0, -1]]}
    spheres:          # the reference collision model: 4 + 5 + 3 spheres
      - {body: upper_arm, from_m: [0, 0, 0], to_m: [0.455, 0, 0], count: 4, radius_m: 0.06}
      - {body: forearm, from_m: [0, 0, 0], to_m: [0.67, 0, 0], count: 5, radius_m: 0.05}
      - {body: gripper, from_m: [0, 0, 0], to_m: [0, 0, 0.25], count: 3, radius_m: 0.04}
object:
  name: beam
  spheres:
    - {from_m: [-0.5, 0, 0], to_m: [0.5, 0, 0], count: 21, radius_m: 0.04}
obstacles:
  - box: {centre_m: [1.0, 0.0, 0.25], half_extents_m: [0.2, 0.15, 0.25]}
  - floor: {height_m: 0.0}
start:          # beam at (0.97, -0.40, 0.30) m, yaw +10 deg
  q_rad: [-0.7949662786409487, 0.9572486361790807, -1.8505151059278777, 0.893266469748797, -0.9694992038403817, 0.5274888063472345, 1.0421068790720203, -1.9867130088454152, 0.9446061297733952, 0.3529558811478014]
goal:           # beam at (1.03, 0.42, 0.32) m, yaw -12 deg
  q_rad: [0.769463142349407, 0.8854717445854533, -1.688988516433037, 0.8035167718475836, 0.9789026525887267, -0.581390258688521, 1.1495050700026306, -2.1000881896027, 0.9505831196000698, -0.37195074844920156]
weights: [1, 1, 1, 0.25, 0.25, 0.25]
planner: {intervals: 25, margin_m: 0.005}
