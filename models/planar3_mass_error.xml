<!--
  planar3_mass_error.xml: planar3.xml (the Table I arm) with wrong mass properties: what the
  plant really is when the controller's Table I parameters are a 20 % underestimate with
  misplaced centres of mass. Model-mismatch case for issue 4.

  What differs from planar3.xml, and why (SI units, radians):
  - Every link is 20 % heavier: m = 1.2 × [10, 8, 2] = [12, 9.6, 2.4] kg, and every principal
    inertia is scaled by 1.2: diaginertia 1.2 × (25, 25, 50) = (30, 30, 60) kg m², so
    Izz = 60 kg m² about the COM. MuJoCo's triangle inequality A + B >= C still holds
    (30 + 30 = 60, the same equality planar3 uses); only Izz acts, all joints turn about z.
  - Every COM is shifted +0.05 m along its link and 0.02 m off the link axis (+y of the link
    frame): lc = [0.85, 0.70, 0.40] m along, 0.02 m across, instead of [0.8, 0.65, 0.35] on the
    axis. An off-axis COM gives gravity and Coriolis terms the Table I structure lacks.
  - Geometry, joints, motors, zero-mass markers ("ee" at the tip, "elbow" at joint 2) and
    the site "tip" are unchanged, so kinematics, forces and the controller's tip are exact; only
    the dynamics are wrong.
  - `cosim verify` reads these masses (the markers add nothing) and passes: the analytic model
    can represent this arm exactly; the mismatch is only against Table I.

  Conventions as planar3.xml: hinges about +z, gravity along -y, one torque motor per joint
  (gear 1), no limits, no contacts, timestep 1 ms, RK4.
-->
<mujoco model="planar3_mass_error">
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
      <inertial pos="0.85 0.02 0" mass="12" diaginertia="30 30 60"/>
      <geom fromto="0 0 0 1.6 0 0"/>
      <body name="elbow" pos="1.6 0 0">
        <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
      </body>
      <body name="link2" pos="1.6 0 0">
        <joint name="joint2"/>
        <inertial pos="0.70 0.02 0" mass="9.6" diaginertia="30 30 60"/>
        <geom fromto="0 0 0 1.3 0 0"/>
        <body name="link3" pos="1.3 0 0">
          <joint name="joint3"/>
          <inertial pos="0.40 0.02 0" mass="2.4" diaginertia="30 30 60"/>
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
