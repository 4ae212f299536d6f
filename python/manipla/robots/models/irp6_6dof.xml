<!-- IRp-6-like arm, 6 DOF: waist, shoulder, elbow, wrist pitch, wrist yaw, wrist roll.
     Standard DH rows [d, a, alpha]: [0.70,0,90deg] [0,0.455,0] [0,0.67,0]
     [0,0,90deg] [0.25,0,0] plus a wrist yaw (local x of the gripper frame)
     between pitch and roll, so the three wrist axes meet in one point; each body frame is DH frame i-1 turned by its
     hinge (local z), so joint i's child body sits at Tz(d) Tx(a) Rx(alpha).
     Capsules are the collision model; "tool" is the gripper frame. -->
<mujoco model="irp6_6dof">
  <compiler angle="radian"/>
  <custom>
    <numeric name="velocity_limit" data="1.5 1.2 1.2 2.0 2.5 3.0"/>
    <numeric name="acceleration_limit" data="3.0 2.5 2.5 4.0 5.0 6.0"/>
  </custom>
  <worldbody>
    <body name="waist" pos="0 0 0">
      <inertial pos="0 0 0.35" mass="20" diaginertia="0.5 0.5 0.2"/>
      <joint name="waist" type="hinge" axis="0 0 1" range="-2.792526803190927 2.792526803190927"/>
      <geom type="capsule" fromto="0 0 0.1 0 0 0.7" size="0.09"/>
      <body name="upper_arm" pos="0 0 0.7" quat="0.7071067811865476 0.7071067811865476 0 0">
        <inertial pos="0.2275 0 0" mass="10" diaginertia="0.05 0.3 0.3"/>
        <joint name="shoulder" type="hinge" axis="0 0 1" range="0.5235987755982988 2.6179938779914944"/>
        <geom type="capsule" fromto="0 0 0 0.455 0 0" size="0.06"/>
        <body name="forearm" pos="0.455 0 0">
          <inertial pos="0.335 0 0" mass="8" diaginertia="0.03 0.3 0.3"/>
          <joint name="elbow" type="hinge" axis="0 0 1" range="-2.6179938779914944 -0.6981317007977318"/>
          <geom type="capsule" fromto="0 0 0 0.67 0 0" size="0.05"/>
          <body name="wrist" pos="0.67 0 0">
            <inertial pos="0 0 0" mass="2" diaginertia="0.005 0.005 0.005"/>
            <joint name="wrist_pitch" type="hinge" axis="0 0 1" range="-1.5707963267948966 1.9198621771937625"/>
            <body name="wrist_yaw_link" pos="0 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
              <inertial pos="0 0 0" mass="1" diaginertia="0.003 0.003 0.003"/>
              <joint name="wrist_yaw" type="hinge" axis="1 0 0" range="-1.7453292519943295 1.7453292519943295"/>
            <body name="gripper" pos="0 0 0">
              <inertial pos="0 0 0.15" mass="1.5" diaginertia="0.005 0.005 0.002"/>
              <joint name="wrist_roll" type="hinge" axis="0 0 1" range="-2.9670597283903604 2.9670597283903604"/>
              <geom type="capsule" fromto="0 0 0 0 0 0.25" size="0.04"/>
              <site name="tool" pos="0 0 0.25"/>
            </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position joint="waist" kp="800"/>
    <position joint="shoulder" kp="800"/>
    <position joint="elbow" kp="600"/>
    <position joint="wrist_pitch" kp="200"/>
    <position joint="wrist_yaw" kp="150"/>
    <position joint="wrist_roll" kp="100"/>
  </actuator>
</mujoco>
