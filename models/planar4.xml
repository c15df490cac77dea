<!--
  planar4.xml: a redundant 4-link planar arm (n = 4 joints, m = 2 task coordinates, null space
  of dimension 2), so that nothing in the harness is tuned to n = 3 or to Table I.
  Its analytic parameters are models/planar4.json (ChainParams format), which matches this file
  exactly (the two marker bodies have zero mass).

  What differs from planar3.xml (SI units, radians):
  - Four links: length l = [1.2, 1.0, 0.8, 0.6] m (reach 3.6 m, as planar3),
    mass m = [8, 6, 4, 2] kg, COM at mid-link lc = [0.6, 0.5, 0.4, 0.3] m on the link axis.
  - Izz about the COM = m l² / 12 of a slender rod, to two significant digits:
    [0.96, 0.50, 0.21, 0.060] kg m² (exact: 0.96, 0.5, 0.2133, 0.06). Realistic values, unlike
    Table I's 50 kg m², so the link masses (not the rotational inertias) dominate M.
    diaginertia = (0.01, Izz, Izz): a rod along x, and A + B >= C holds (0.01 + Izz > Izz).

  Same conventions as planar3.xml: every hinge turns about +z, q = 0 lays the arm along +x,
  gravity along -y, one torque motor per joint (gear 1, no control limits), no joint limits,
  contacts disabled, timestep 1 ms, RK4, site "tip" at the end of link 4, marker bodies "ee"
  (at the tip, on link 4) and "elbow" (at joint 2, on link 1), each with an explicit inertial at
  its origin because xfrc_applied acts at a body's centre of mass; zero mass and inertia, as in
  planar3.xml, so they add nothing to the dynamics.
  <size nstack> keeps each mjData small.
-->
<mujoco model="planar4">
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
      <inertial pos="0.6 0 0" mass="8" diaginertia="0.01 0.96 0.96"/>
      <geom fromto="0 0 0 1.2 0 0"/>
      <body name="elbow" pos="1.2 0 0">
        <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
      </body>
      <body name="link2" pos="1.2 0 0">
        <joint name="joint2"/>
        <inertial pos="0.5 0 0" mass="6" diaginertia="0.01 0.5 0.5"/>
        <geom fromto="0 0 0 1.0 0 0"/>
        <body name="link3" pos="1.0 0 0">
          <joint name="joint3"/>
          <inertial pos="0.4 0 0" mass="4" diaginertia="0.01 0.21 0.21"/>
          <geom fromto="0 0 0 0.8 0 0"/>
          <body name="link4" pos="0.8 0 0">
            <joint name="joint4"/>
            <inertial pos="0.3 0 0" mass="2" diaginertia="0.01 0.06 0.06"/>
            <geom fromto="0 0 0 0.6 0 0"/>
            <site name="tip" pos="0.6 0 0" size="0.05"/>
            <body name="ee" pos="0.6 0 0">
              <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="motor1" joint="joint1"/>
    <motor name="motor2" joint="joint2"/>
    <motor name="motor3" joint="joint3"/>
    <motor name="motor4" joint="joint4"/>
  </actuator>
</mujoco>
