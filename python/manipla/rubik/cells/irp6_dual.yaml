# The shipped dual-arm Rubik cell: two IRp-6-like 6-DOF arms facing each
# other across a table, a standard 57 mm cube, a fixed camera above.
# Frames as in the seed: world F_w (floor, z up), arm bases F_b_i, gripper
# (tool) frames F_e_i, cube F_o, camera F_c. Units are in the field names
# (_m metres, _deg degrees); schema: docs/schemas/rubik-cell.schema.json.
name: irp6-dual
arms:
  - name: left
    robot: irp6_6dof           # a shipped model, or a path to an MJCF/URDF file
    tool_frame: tool
    base: {xyz_m: [-0.7, 0, 0]}
    home_deg: [0, 150, -150, 90, 0, 0]
  - name: right
    robot: irp6_6dof
    tool_frame: tool
    base: {xyz_m: [0.7, 0, 0], rpy_deg: [0, 0, 180]}
    home_deg: [0, 150, -150, 90, 0, 0]
cube:
  size_m: 0.057
  handling_point_m: [0, 0, 0.9]  # where the cube is held while it is solved
  stand_m: [0, -0.3, 0.5285]     # where it waits on the table (centre of the cube)
table: {centre_m: [0, -0.2, 0.25], half_extents_m: [0.3, 0.3, 0.25]}
camera: {xyz_m: [0, -0.3, 1.8], look_at_m: [0, -0.3, 0.5]}
gripper:
  jaw_width_m: 0.015             # narrower than a cubie (s/3): side-by-side grasps fit
  finger_length_m: 0.045
  finger_radius_m: 0.005
  palm_radius_m: 0.04
  pregrasp_distance_m: 0.08      # approach and retreat along the face normal
  tip_gap_m: 0.003               # fingertips stop this short of the gripped layers' boundary
  solo_hold_layers: 2          # one arm holding the cube alone sideways grips two layers
clearance_m: 0.005               # required distance between bodies that do not touch
