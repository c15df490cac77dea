<!--
  planar3.xml: the redundant 3-link planar arm of the paper's Table I.

  Conventions (SI units, radians):
  - The arm moves in the world x-y plane; every hinge turns about +z. q = 0 lays the arm along +x.
  - Gravity acts along -y (a vertical plane). For a horizontal plane set gravity to zero: the
    scenario field "gravity": false, or gravity="0 0 0" below.
  - Link i: length l = [1.6, 1.3, 0.7] m, mass m = [10, 8, 2] kg, centre of mass at
    lc = [0.8, 0.65, 0.35] m along the link, Izz = 50 kg m² about the COM.
    MuJoCo requires the principal inertias to satisfy A + B >= C; Izz = 50 is kept with
    Ixx = Iyy = 25, which leaves the planar dynamics of Table I exact (only Izz acts when every
    joint turns about z).
  - One torque motor per joint (gear 1, no control limits), no joint limits, no contacts.
  - Site "tip" marks the end-effector (the tip of link 3).
  - Bodies "ee" (at the tip) and "elbow" (at joint 2, on link 1) are the points external forces
    act on: MuJoCo applies xfrc_applied at a body's centre of mass (xipos), so each carries an
    explicit inertial at its own origin, with zero mass and zero inertia. MuJoCo 2.2 accepts
    that for a welded body (no joint): it places xipos at the inertial's pos and adds nothing to
    M, C q̇ or g, so this file is Table I exactly (tests/plant_paths.rs: M to 1.7e-13, x and J
    to 1.2e-15 against the Table I model; `cosim inspect` shows it at one state). A model without a body at the tip gets one
    of these added in memory when it is loaded (src/mjcf/tip_body.rs).
  - <size nstack njmax nconmax> keeps each mjData small: 2.2's default reserves ~10 MB of
    stack and zeroes ~2 MB of constraint arrays per data (20 rows cover the dry-friction rows a
    sweep may add; the arm has no contacts).
-->
<mujoco model="planar3">
  <compiler angle="radian" autolimits="false"/>
  <size nstack="20000" njmax="20" nconmax="5"/>
  <option timestep="0.001" gravity="0 -9.81 0" integrator="RK4">
    <flag contact="disable"/>
  </option>

  <default>
    <joint type="hinge" axis="0 0 1" damping="0" armature="0" frictionloss="0" limited="false"/>
    <geom type="capsule" size="0.04" contype="0" conaffinity="0" rgba="0.3 0.5 0.8 1"/>
    <motor gear="1" ctrllimited="false"/>
  </default>

  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="joint1"/>
      <inertial pos="0.8 0 0" mass="10" diaginertia="25 25 50"/>
      <geom fromto="0 0 0 1.6 0 0"/>
      <body name="elbow" pos="1.6 0 0">
        <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
      </body>
      <body name="link2" pos="1.6 0 0">
        <joint name="joint2"/>
        <inertial pos="0.65 0 0" mass="8" diaginertia="25 25 50"/>
        <geom fromto="0 0 0 1.3 0 0"/>
        <body name="link3" pos="1.3 0 0">
          <joint name="joint3"/>
          <inertial pos="0.35 0 0" mass="2" diaginertia="25 25 50"/>
          <geom fromto="0 0 0 0.7 0 0"/>
          <site name="tip" pos="0.7 0 0" size="0.05"/>
          <body name="ee" pos="0.7 0 0">
            <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="motor1" joint="joint1"/>
    <motor name="motor2" joint="joint2"/>
    <motor name="motor3" joint="joint3"/>
  </actuator>
</mujoco>
