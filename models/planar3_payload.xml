<!--
  planar3_payload.xml: planar3.xml (the Table I arm) carrying an UNMODELLED 1 kg payload rigidly
  attached at the tip. Model-mismatch case for issue 4.

  What differs from planar3.xml, and why:
  - Body "payload" (after "ee", so every body id of planar3 is unchanged: link1 1, elbow 2,
    link2 3, link3 4, ee 5, payload 6) is welded to link3 at the tip (0.7 m along link 3):
    mass 1 kg, COM exactly at the tip, a small inertia (a 5 cm solid sphere: 2/5 m r² = 1e-3
    kg m²). Nothing else changes.
  - To the controller using Table I (or planar3's own parameters) this is an unmeasured tip force
    of m g = 9.81 N along -y (plus 1 kg of unmodelled tip inertia in motion). NOTES.md
    "Mismatch": at rest the tip sags by m g / (Kp_ctrl Υ) ≈ 1.36 mm for the consistent set.
  - `cosim verify` folds the payload into link 3 (from_mjcf combines welded bodies exactly):
    link 3 becomes 3 kg with its COM at 0.466667 m and Izz = 50.082667 kg m² about it
    (tests/models.rs), and the analytic model of that chain matches MuJoCo to round-off.
  - Forces and the controller's tip are unchanged: the marker bodies "ee" (zero mass, COM at the
    tip; comes first, so `tip_marker_body` finds it) and "elbow" and the site "tip" are as in
    planar3.xml. The payload's COM also sits at the tip, so a force applied to either body
    through xfrc_applied acts at the same point.

  Conventions as planar3.xml (SI units, radians): hinges about +z, gravity along -y, one torque
  motor per joint (gear 1), no limits, no contacts, timestep 1 ms, RK4.
-->
<mujoco model="planar3_payload">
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
          <!-- The unmodelled payload: welded (no joint), 1 kg, COM at the tip. -->
          <body name="payload" pos="0.7 0 0">
            <inertial pos="0 0 0" mass="1" diaginertia="1e-3 1e-3 1e-3"/>
            <geom type="sphere" size="0.08" rgba="0.8 0.4 0.2 1"/>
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
