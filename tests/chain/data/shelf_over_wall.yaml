# Generated (seed 55 of a shelf variant of manipla.chain.generated), fixed here.
# Feasible: OMPL projected BKPIECE1 finds a collision-free closed path (1.0 s CPU).
name: shelf_over_wall
arms:
- name: left
  robot: irp6_6dof
  base:
    xyz: [0.0, 0.0, 0.0]
  grasp:
    xyz: [-0.5, 0.0, 0.0]
    R:
    - [1, 0, 0]
    - [0, -1, 0]
    - [0, 0, -1]
  spheres: &id001
  - body: upper_arm
    from: [0, 0, 0]
    to: [0.455, 0, 0]
    count: 4
    radius: 0.06
  - body: forearm
    from: [0, 0, 0]
    to: [0.67, 0, 0]
    count: 5
    radius: 0.05
  - body: gripper
    from: [0, 0, 0]
    to: [0, 0, 0.25]
    count: 3
    radius: 0.04
- name: right
  robot: irp6_6dof
  base:
    xyz: [2.0, 0.0, 0.0]
    rpy_deg: [0, 0, 180]
  grasp:
    xyz: [0.5, 0.0, 0.0]
    R:
    - [-1, 0, 0]
    - [0, 1, 0]
    - [0, 0, -1]
  spheres: *id001
object:
  name: beam
  spheres:
  - from: [-0.5, 0, 0]
    to: [0.5, 0, 0]
    count: 21
    radius: 0.04
start:
  guess_deg: [-30, 100, -130, 30, 0, 30, 30, 100, -130, 30, 0, -30]
  object:
    xyz: [0.9693, -0.4129, 0.3522]
    rpy_deg: [0, 0, 2.68]
goal:
  guess_deg: [30, 100, -130, 30, 0, -30, -30, 100, -130, 30, 0, 30]
  object:
    xyz: [1.0172, 0.3865, 0.4457]
    rpy_deg: [-13.20154668755932, -8.64, -10.58]
planner: {intervals: 25, margin: 0.005}
obstacles:
- box:
    name: wall
    centre: [0.9718, -0.027, 0.2838]
    half_extents: [0.2739, 0.0341, 0.2838]
    rpy_deg: [0, 0, 5.06]
- floor: {height: 0.0}
- box:
    centre: [0.7580944017439188, -0.1578635798942999, 0.848725519113344]
    half_extents: [0.24025917896210372, 0.08246209545879343, 0.05]
description: 'A thin wall under the straight path and a shelf above the start side: no bend of the desired
  path along a world axis is admissible; one off the axes is.'
