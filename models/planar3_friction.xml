<!--
  planar3_friction.xml: planar3.xml (the Table I arm) with joint losses on every joint:
  viscous damping, dry (Coulomb) friction and rotor inertia. Model-mismatch case for issue 4.

  What differs from planar3.xml, and why (SI units, radians):
  - damping = 2 N m s/rad on every joint: a passive torque -2 q̇_i. The analytic model can
    represent it (LinkParams.damping), so a controller given this file's parameters compensates
    it; one given Table I does not.
  - armature = 0.5 kg m² on every joint: rotor inertia added to M_ii (LinkParams.armature).
  - frictionloss = 1 N m on every joint: dry friction, which the analytic model CANNOT
    represent (`cosim verify` lists it under "unmodelled"). MuJoCo implements it as a
    dof friction-loss constraint (one efc row per joint, force bounded by ±1 N m) in the
    constraint solver. It does not need contacts: the flag that switches it off is
    mjDSBL_FRICTIONLOSS, not mjDSBL_CONTACT, so it acts with <flag contact="disable"/> below;
    tests/models.rs checks that it does (a torque below 1 N m on top of gravity compensation
    does not move the joint, one above it does). Being a soft constraint it creeps slightly
    under a sub-threshold load: measured from the Section IV start with gravity compensated,
    +0.5 N m on joint 3 moves q by 2.0e-5 rad in 1 s (8.8e-3 rad without frictionloss) while
    the friction torque reads -0.49996 N m; +3 N m slips (2.7e-2 rad, friction saturated at
    1 N m on every joint).
  - <size njmax nconmax>: the friction rows need the constraint arrays; small bounds keep each
    mjData small (the 2.2 defaults reserve room for 500 rows).

  Unchanged: geometry, masses, inertias, motors, zero-mass markers ("ee" at the tip,
  "elbow" at joint 2) and the site "tip". Conventions as planar3.xml: hinges about +z, gravity along
  -y, one torque motor per joint (gear 1), no limits, no contacts, timestep 1 ms, RK4.
-->
<mujoco model="planar3_friction">
  <compiler angle="radian" autolimits="false"/>
  <size nstack="20000" njmax="20" nconmax="5"/>
  <option timestep="0.001" gravity="0 -9.81 0" integrator="RK4">
    <flag contact="disable"/>
  </option>

  <default>
    <joint type="hinge" axis="0 0 1" damping="2" armature="0.5" frictionloss="1" limited="false"/>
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
