# The framework's demonstration: a UI starts the task, an MP coordinates two
# arms simulated in one MuJoCo world, a force VSP and a camera VSP sense it.
# Both ECPs ramp their arms to a pose with the tool pointing down over a
# common block (synchronised: the MP waits for both reports), then the MP
# orders ecp2 to push down on the block with 20 N; ecp2 sends the force task
# to its EDP (task-frame position-force control) and watches the wrist force
# published by the force VSP until it has stayed within 1 N for 0.3 s. The
# UI shows every state change and ends the session when the MP reports the
# task done.
#
# In-process every agent shares the one world. Over Zenoh the agents of a
# `process` group share a process and its world: here the EDPs and VSPs form
# the group "cell" (one world, as in-process); give each EDP a process of
# its own instead and each owns a one-arm world, with a VSP in the process
# of the arm it senses.
cycle_s: 0.002
world:
  arms:
    - {name: edp1, robot: irp6_5dof, base_m: [0.0, 0.0, 0.0], yaw_deg: 0, q0_rad: [0.4, 1.75, -1.5, 0.0, 0.0]}
    - {name: edp2, robot: irp6_5dof, base_m: [1.6, 0.0, 0.0], yaw_deg: 180, q0_rad: [-0.4, 1.75, -1.5, 0.0, 0.0]}
  blocks:
    - {name: block, centre_m: [0.8, 0.0, 0.755], half_extents_m: [0.2, 0.15, 0.1]}
  camera: {eye_m: [2.6, -2.2, 1.9], target_m: [0.8, 0.0, 0.7]}
agents:
  - name: ui
    role: UI
    kernel: "manipla.agents.ui:ui"
    args: {me: ui, mp: mp}
    period_s: 0.01
  - name: mp
    role: MP
    kernel: "manipla.agents.kernels:coordinator"
    args: {ecps: [ecp1, ecp2], pusher: ecp2, watch: [ecp1, ecp2, edp1, edp2, force2], deadline: 0.2, start_on: start}
    period_s: 0.002
  - name: ecp1
    role: ECP
    kernel: "manipla.agents.kernels:reach_and_push"
    args: {me: ecp1, edp: edp1, goal: [0.0, 1.5707963, -1.5707963, 0.0, 0.0], speed: 0.6}
    period_s: 0.002
  - name: ecp2
    role: ECP
    kernel: "manipla.agents.kernels:reach_and_push"
    args: {me: ecp2, edp: edp2, goal: [0.0, 1.5707963, -1.5707963, 0.0, 0.0], speed: 0.6,
           push_axis: 2, push_force: 20.0, force_topic: force2/wrench}
    period_s: 0.002
  - name: edp1
    role: EDP
    kernel: "manipla.agents.kernels:mujoco_edp"
    args: {name: edp1, period: 0.002}
    period_s: 0.002
    process: cell
  - name: edp2
    role: EDP
    kernel: "manipla.agents.kernels:mujoco_edp"
    args: {name: edp2, period: 0.002}
    period_s: 0.002
    process: cell
  - name: force2
    role: VSP
    kernel: "manipla.agents.vsp:force_vsp"
    args: {me: force2, arm: edp2}
    period_s: 0.002
    process: cell
  - name: camera
    role: VSP
    kernel: "manipla.agents.vsp:camera_vsp"
    args: {me: camera, width: 160, height: 120}
    period_s: 0.2
    process: cell
