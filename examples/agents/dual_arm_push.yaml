# The framework's demonstration: UI-less MP coordinating two arms simulated in
# MuJoCo. Both ECPs ramp their arms to a pose with the tool pointing down
# (synchronised: the MP waits for both reports), then the MP orders ecp2 to
# push down on a fixed block with 20 N; ecp2 sends the force task to its EDP
# (task-frame position-force control) and watches the wrist force sensor until
# the force has stayed within 1 N for 0.3 s. Each EDP owns a one-arm world.
cycle: 0.002
agents:
  - name: mp
    role: MP
    kernel: "manipla.agents.kernels:coordinator"
    args: {ecps: [ecp1, ecp2], pusher: ecp2, watch: [ecp1, ecp2, edp1, edp2], deadline: 0.2}
    period: 0.002
  - name: ecp1
    role: ECP
    kernel: "manipla.agents.kernels:reach_and_push"
    args: {me: ecp1, edp: edp1, goal: [0.0, 1.5707963, -1.5707963, 0.0, 0.0], speed: 0.6}
    period: 0.002
  - name: ecp2
    role: ECP
    kernel: "manipla.agents.kernels:reach_and_push"
    args: {me: ecp2, edp: edp2, goal: [0.0, 1.5707963, -1.5707963, 0.0, 0.0], speed: 0.6, push_axis: 2, push_force: 20.0}
    period: 0.002
  - name: edp1
    role: EDP
    kernel: "manipla.agents.kernels:mujoco_edp"
    args: {name: edp1, robot: irp6_5dof, q0: [0.4, 1.75, -1.5, 0.0, 0.0], period: 0.002}
    period: 0.002
  - name: edp2
    role: EDP
    kernel: "manipla.agents.kernels:mujoco_edp"
    args: {name: edp2, robot: irp6_5dof, q0: [-0.4, 1.75, -1.5, 0.0, 0.0], period: 0.002,
           block: {centre: [0.67, 0.0, 0.755], half_extents: [0.15, 0.15, 0.1]}}
    period: 0.002
