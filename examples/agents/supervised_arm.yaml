# One IRp-6-like arm simulated in MuJoCo: the EDP drives it (computed-torque
# joint control), the ECP ramps its joint targets to a goal at 0.5 rad/s, and
# the MP supervises both; if either stops (deadline or, on Zenoh, its process
# dies), the MP tells the ECP to hold and reports the motion interrupted.
cycle_s: 0.002
agents:
  - name: mp
    role: MP
    kernel: "manipla.agents.kernels:supervisor"
    args: {watch: [edp1, ecp1], deadline: 0.2, task: reach}
    period_s: 0.002
  - name: ecp1
    role: ECP
    kernel: "manipla.agents.kernels:joint_mover"
    args: {edp: edp1, goal: [0.5, 1.2, -1.2, 0.3, 0.2], speed: 0.5}
    period_s: 0.002
  - name: edp1
    role: EDP
    kernel: "manipla.agents.kernels:mujoco_edp"
    args: {name: edp1, robot: irp6_5dof, q0: [0.0, 1.0, -1.5, 0.5, 0.0], period: 0.002}
    period_s: 0.002
