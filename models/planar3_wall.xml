<!--
  planar3_wall.xml: planar3.xml (the Table I arm) pressing into a fixed wall. The interaction
  force comes from MuJoCo's contact model and is read from a force sensor at the tip; the
  harness applies nothing. Contact case for issue 4.

  What differs from planar3.xml, and why (SI units, radians):
  - Contacts are ENABLED (no <flag contact="disable"/>), but only between the wall and the tip
    sphere: contype/conaffinity are 0 on every link geom (the default class below), the wall has
    contype 0 / conaffinity 1 and the sphere contype 1 / conaffinity 0, and MuJoCo collides two
    geoms only if (contype1 & conaffinity2) | (contype2 & conaffinity1) is non-zero.
  - Body "wall" (after the arm, so every arm body id is as in planar3: link1 1, elbow 2, link2 3,
    link3 4, ee 5, wall 6) is a jointless body in the world: `from_mjcf` treats it as environment
    and ignores it. Its box geom spans x in [0.46, 0.56] m, y in [1.75, 2.45] m: the face the tip
    touches is the vertical plane x = 0.46 m. The y extent keeps the box clear of links 1 and 2
    near the Section IV start (link 2 crosses x = 0.46 at y ≈ 1.58 m).
  - A sphere geom of radius r = 0.01 m sits on the "ee" marker body, centred on the tip. Its
    explicit zero-mass inertial is unchanged (an explicit <inertial> overrides geom-derived mass),
    so the arm's dynamics are planar3's exactly while the contact is not active. Contact begins
    when the TIP (site "tip", the controller's x) reaches x = 0.46 - r = 0.45 m: the Section IV
    start (tip at [0.4, 2.0], link 3 along +x, q0 ≈ [1.022148, 1.609267, -2.631415]) is 5 cm
    short of it, so a controller whose target x0 lies beyond x = 0.45 presses into the wall.
  - Contact parameters (both geoms carry the same, so MuJoCo's mixing changes nothing):
    condim 3 with friction 1 (tangential force up to |f_n|; Coulomb cone, pyramidal), MuJoCo's
    default soft-contact parameters written out: solref = "0.02 1" (time constant 0.02 s = 20 dt,
    critically damped; MuJoCo advises a time constant >= 2 dt for stability) and
    solimp = "0.9 0.95 0.001". At rest MuJoCo's soft constraint behaves like a spring of
    roughly d / ((1 - d) d_max² τ² ζ²) × m_eff ≈ 2.5e4 s⁻² × m_eff (d ≈ 0.9 at these shallow
    penetrations), m_eff the arm's effective mass along the wall normal: measured (tests/
    models.rs) 1.0e6 to 1.3e6 N/m near the Section IV start, i.e. 1.8e-5 to 2.1e-5 m of
    penetration for 20 N and 2.3e-5 m for 30 N. Stable at dt = 1 ms with RK4 (the contact is re-detected at every RK4
    stage); Euler is not needed.
  - noslip_iterations = 20: MuJoCo's soft friction alone lets a sticking contact creep under a
    sustained tangential load (measured 3.4e-4 m/s along the wall for 8 N tangential on 20 N
    normal), which would look like a slow controller drift; the no-slip post-solver removes
    that (measured 3.4e-6 m/s, tests/models.rs) and moves the normal force by < 0.1 %.
  - Site "ft" on "ee" (at the tip, in the ee frame, i.e. rotated with link 3) and the force
    sensor "tip_force" (3 values in sensordata). SIGN AND FRAME: MuJoCo's force sensor returns
    the force that the PARENT body (link3) exerts on the sensor's body (ee), expressed in the
    SITE frame: sensordata = R_ftᵀ f_(link3→ee), R_ft = site_xmat of "ft" (row-major 3×3).
    ee is massless (zero mass and inertia), so f_(link3→ee) + f_contact = 0 exactly and the contact
    force ON the robot in the world frame is  f = -R_ft · sensordata  (its x, y components).
    tests/models.rs checks this against a known push: robot torque τ = g(q) + Jᵀ p pushing with
    p on the wall gives f = -p. Anything else acting on ee (an xfrc_applied push from the
    harness) is included in the reading, as with a real wrist force/torque sensor.
    Measured (tests/models.rs, pushes of 20-32 N with link 3 at -0.03 and 0.6 rad): -R_ft ·
    sensordata equals the contact force that balances the rigid-body dynamics to 1e-15
    (relative; ee is massless), and the commanded push to 3e-6 (normal push) / 0.25 % (with a
    tangential part).
  - The contact acts on the sphere's surface, r = 1 cm beyond the tip along the wall normal,
    not at the tip: a tangential force f_t has a moment r f_t about the tip that a tip-force
    controller does not see (the sensor reports force only). With condim 3 there is no rolling
    friction, so the sphere rolls along the wall unless the null-space control holds link 3.
  - Timing: sensordata is computed in mj_forward at the START of mj_step, so after a step it
    describes the state before the step (as xpos does); call mj_forward to refresh it.
  - <size njmax nconmax>: one sphere-box contact needs 4 constraint rows (pyramidal condim 3);
    small bounds keep each mjData small (2.2's defaults reserve 500 rows).

  Unchanged from planar3.xml: links, masses, inertias, motors (gear 1), site "tip", marker
  "elbow", hinges about +z, gravity along -y, no limits, timestep 1 ms, RK4.
-->
<mujoco model="planar3_wall">
  <compiler angle="radian" autolimits="false"/>
  <size nstack="20000" njmax="40" nconmax="10"/>
  <option timestep="0.001" gravity="0 -9.81 0" integrator="RK4" noslip_iterations="20"/>

  <default>
    <joint type="hinge" axis="0 0 1" damping="0" armature="0" frictionloss="0" limited="false"/>
    <geom type="capsule" size="0.04" contype="0" conaffinity="0" rgba="0.3 0.5 0.8 1"/>
    <motor gear="1" ctrllimited="false"/>
    <default class="contact">
      <geom condim="3" friction="1 0.005 0.0001" solref="0.02 1" solimp="0.9 0.95 0.001"/>
    </default>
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
            <!-- The contact point: the only geom of the arm that collides. -->
            <geom name="tip_sphere" class="contact" type="sphere" size="0.01" contype="1"
                  conaffinity="0" rgba="0.9 0.2 0.2 1"/>
            <site name="ft" pos="0 0 0" size="0.02"/>
          </body>
        </body>
      </body>
    </body>
    <!-- The environment: world-fixed, face at x = 0.46 m. -->
    <body name="wall" pos="0.51 2.1 0">
      <geom name="wall" class="contact" type="box" size="0.05 0.35 0.1" contype="0"
            conaffinity="1" rgba="0.6 0.6 0.6 0.5"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="motor1" joint="joint1"/>
    <motor name="motor2" joint="joint2"/>
    <motor name="motor3" joint="joint3"/>
  </actuator>

  <sensor>
    <force name="tip_force" site="ft"/>
  </sensor>
</mujoco>
